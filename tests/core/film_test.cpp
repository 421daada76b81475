// The film: batch variance is an unbiased estimate of the variance of the pixel mean,
// non-finite radiance is reported with the pixel and sample that replay it, and the
// reconstruction reproduces a constant with any filter.
#include "core/film.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>

using namespace lambert;

TEST_CASE("film: the batch variance estimates the variance of the pixel mean", "[film]") {
    // Radiance uniform in [0, 1) per sample, whatever the position: Var(mean) = 1/(12·spp).
    FilmOptions o;
    o.width = o.height = 64;
    o.spp = 32;
    o.batches = 8;
    o.progress = false;
    const FilmResult r = render_film(o, [](const FilmSample &, Rng &rng) { return RGB(rng.uniform()); });
    REQUIRE(r.spp == 32);
    REQUIRE(r.batches == 8);
    double sum = 0, sum2 = 0, mean_sum = 0;
    const double n = 64.0 * 64.0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const double v = r.variance.at(x, y, 0);
            sum += v, sum2 += v * v, mean_sum += r.image.at(x, y, 0);
        }
    const double mean_var = sum / n, se = std::sqrt((sum2 / n - mean_var * mean_var) / n);
    const double exact = 1.0 / (12.0 * 32);
    INFO("mean estimated variance " << mean_var << " ± " << se << ", exact " << exact);
    REQUIRE(std::abs(mean_var - exact) < 5 * se);
    // The pixel means themselves: their mean is ½ within 5σ of its n pixels.
    REQUIRE(std::abs(mean_sum / n - 0.5) < 5 * std::sqrt(exact / n));
}

TEST_CASE("film: a non-finite sample names its pixel and sample", "[film]") {
    FilmOptions o;
    o.width = 8, o.height = 6, o.spp = 4, o.batches = 2;
    o.progress = false;
    try {
        render_film(o, [](const FilmSample &s, Rng &) { return s.x == 3 && s.y == 2 && s.index == 3 ? RGB(NAN) : RGB(1.0); });
        FAIL("no NumericError");
    } catch (const NumericError &e) {
        REQUIRE(std::string(e.what()).find("pixel (3, 2) sample 3") != std::string::npos);
        REQUIRE(std::string(e.what()).find("--debug-pixel 3,2") != std::string::npos);
    }
}

TEST_CASE("film: every filter reproduces a constant, also at the image border", "[film]") {
    for (const Filter f : {make_filter("box"), make_filter("box", 1.5), make_filter("gaussian"), make_filter("gaussian", 2.5, 1.0)}) {
        FilmOptions o;
        o.width = 13, o.height = 7, o.spp = 9, o.batches = 1;
        o.filter = f;
        o.progress = false;
        const FilmResult r = render_film(o, [](const FilmSample &, Rng &) { return RGB(0.25, 0.5, 2.0); });
        for (int y = 0; y < 7; ++y)
            for (int x = 0; x < 13; ++x) {
                REQUIRE(r.image.at(x, y, 0) == Approx(0.25).epsilon(1e-6));
                REQUIRE(r.image.at(x, y, 2) == Approx(2.0).epsilon(1e-6));
            }
    }
}

TEST_CASE("film: batches are stratified, and a pixel's samples replay alone", "[film]") {
    FilmOptions o;
    o.width = 5, o.height = 4, o.spp = 18, o.batches = 2;  // 9 per batch: 3 × 3 strata
    o.progress = false;
    const BatchLayout layout = batch_layout(o);
    REQUIRE(layout.per_batch == 9);
    REQUIRE(layout.nx * layout.ny == 9);
    std::vector<FilmSample> seen;
    std::vector<double> draws;
    visit_pixel_samples(o, 2, 1, [&](const FilmSample &s, Rng &rng) {
        seen.push_back(s);
        draws.push_back(rng.uniform());
    });
    REQUIRE(seen.size() == 18);
    for (int b = 0; b < 2; ++b) {
        std::vector<int> cells(9, 0);
        for (int k = 0; k < 9; ++k) {
            const FilmSample &s = seen[b * 9 + k];
            REQUIRE(s.index == b * 9 + k);
            const int cx = static_cast<int>((s.film.x - 2) * 3), cy = static_cast<int>((s.film.y - 1) * 3);
            ++cells[cy * 3 + cx];
        }
        for (int c : cells) REQUIRE(c == 1);  // one sample per stratum in each batch
    }
    // render_film hands the same samples to the same pixel.
    std::vector<double> in_render(18, -1);
    render_film(o, [&](const FilmSample &s, Rng &rng) {
        const double u = rng.uniform();
        if (s.x == 2 && s.y == 1) in_render[s.index] = u;
        return RGB(0.0);
    });
    REQUIRE(in_render == draws);
}

namespace {
Image render(int w, int h, int spp, const Filter &f, std::uint64_t seed, const std::function<RGB(Point2)> &L) {
    FilmOptions o;
    o.width = w, o.height = h, o.spp = spp, o.filter = f, o.seed = seed, o.progress = false;
    return render_film(o, [&](const FilmSample &s, Rng &) { return L(s.film); }).image;
}
}  // namespace

TEST_CASE("film: box pixels average their own samples, a Gaussian wider than a pixel mixes neighbours", "[film]") {
    // L = film x: with k × k jittered samples the mean x of a pixel is within 1/(2k) of its centre.
    const Image ramp = render(8, 4, 16, make_filter("box"), 1, [](Point2 p) { return RGB(p.x); });
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 8; ++x) REQUIRE(std::abs(ramp.at(x, y, 0) - (x + 0.5)) <= 1.0 / 8 + 1e-6);
    // A step in x becomes a ramp.
    const Image step = render(6, 1, 16, make_filter("gaussian", 1.5, 0.5), 3, [](Point2 p) { return RGB(p.x < 3 ? 0.0 : 1.0); });
    REQUIRE(step.at(2, 0, 0) > 0.0f);
    REQUIRE(step.at(3, 0, 0) < 1.0f);
    REQUIRE(step.at(0, 0, 0) == 0.0f);
    REQUIRE(step.at(5, 0, 0) == 1.0f);
    REQUIRE_THROWS(make_filter("mitchell"));
}

TEST_CASE("film: splats of radiance over film density add that radiance to the pixels they cover", "[film]") {
    // Each sample splats 2/p(x) at a uniformly random film point x (density p = 1/(16·8) per
    // pixel²): pixel p gets Σ C·w̄/N, whose expectation is 2 (w̄ integrates to 1), here within
    // 5σ of the batch variance.
    for (const Filter f : {make_filter("box"), make_filter("gaussian")}) {
        FilmOptions o;
        o.width = 16, o.height = 8, o.spp = 64, o.batches = 16, o.filter = f, o.splats = true, o.progress = false;
        const FilmResult r = render_film(o, [](const FilmSample &s, Rng &rng) {
            s.splats->add({rng.uniform() * 16, rng.uniform() * 8}, RGB(2.0 * 16 * 8));
            return RGB(0.0);
        });
        // Away from the border, where the filter reaches outside the film.
        for (int y = 2; y < 6; ++y)
            for (int x = 2; x < 14; ++x) REQUIRE(std::abs(r.image.at(x, y, 0) - 2.0) < 5 * std::sqrt(r.variance.at(x, y, 0)));
    }
}
