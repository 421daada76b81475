#include "core/film.h"

#include "core/error.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/memory.h"
#include "core/progress.h"
#include "core/sampling.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>

namespace lambert {

double Filter::weight(double dx, double dy) const {
    if (std::abs(dx) > radius || std::abs(dy) > radius) return 0;
    if (type == Type::box) return 1;
    auto g = [this](double d) { return std::max(0.0, std::exp(-d * d / (2 * sigma * sigma)) - std::exp(-radius * radius / (2 * sigma * sigma))); };
    return g(dx) * g(dy);
}

double Filter::integral() const {
    if (type == Type::box) return 4 * radius * radius;
    // Separable: (∫ g)², by the midpoint rule, fine enough for 1e-9.
    const int n = 20000;
    double sum = 0;
    for (int k = 0; k < n; ++k) {
        const double d = -radius + (k + 0.5) * 2 * radius / n;
        sum += std::max(0.0, std::exp(-d * d / (2 * sigma * sigma)) - std::exp(-radius * radius / (2 * sigma * sigma)));
    }
    const double g = sum * 2 * radius / n;
    return g * g;
}

Filter make_filter(const std::string &name, double radius, double sigma) {
    Filter f;
    if (name == "box") {
        f.type = Filter::Type::box;
        f.radius = radius > 0 ? radius : 0.5;
    } else if (name == "gaussian") {
        f.type = Filter::Type::gaussian;
        f.radius = radius > 0 ? radius : 1.5;
        f.sigma = sigma > 0 ? sigma : 0.5;
    } else {
        throw InputError("--filter", "unknown filter '" + name + "' (expected box or gaussian)");
    }
    return f;
}

BatchLayout batch_layout(const FilmOptions &o) {
    BatchLayout b;
    b.per_batch = std::max(1, o.spp / std::max(1, o.batches));
    // The most nearly square nx × ny = per_batch.
    b.nx = static_cast<int>(std::sqrt(static_cast<double>(b.per_batch)));
    while (b.per_batch % b.nx != 0) --b.nx;
    b.ny = b.per_batch / b.nx;
    return b;
}

namespace {
constexpr std::uint64_t kPositionStream = 0x706f73;  // "pos"

[[noreturn]] void throw_non_finite(const FilmSample &s, const RGB &L, const char *what) {
    char message[240];
    std::snprintf(message, sizeof message, "pixel (%d, %d) sample %d gave a non-finite %s (%g, %g, %g): replay it with --debug-pixel %d,%d",
                  s.x, s.y, s.index, what, L.x, L.y, L.z, s.x, s.y);
    throw NumericError(message);
}

/// The samples of pixel (x, y) in one batch, in order.
template <class Visit>
void pixel_batch(const FilmOptions &o, const BatchLayout &layout, int x, int y, int batch, std::vector<Point2> &u, SplatSink *splats,
                 Visit &&visit) {
    Rng positions(o.seed, hash(x, y, batch, kPositionStream));
    if (o.stratified) {
        warp::stratified_2d(layout.nx, layout.ny, positions, u);
    } else {
        u.resize(static_cast<std::size_t>(layout.per_batch));
        for (Point2 &p : u) p = {positions.uniform(), positions.uniform()};
    }
    FilmSample s;
    s.x = x, s.y = y, s.batch = batch, s.strata = layout.per_batch;
    s.pixel_key = hash(o.seed, x, y, batch);
    // Splats are checked as the sample's radiance is: a non-finite one names its sample.
    struct Checked final : SplatSink {
        SplatSink *inner;
        const FilmSample *sample;
        Checked(SplatSink *i, const FilmSample *s) : inner(i), sample(s) {}
        void add(Point2 film, const RGB &v) override {
            if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) throw_non_finite(*sample, v, "splat");
            inner->add(film, v);
        }
    } checked(splats, &s);
    s.splats = splats ? &checked : nullptr;
    for (int k = 0; k < layout.per_batch; ++k) {
        check_interrupt();  // a relaxed atomic load per sample
        s.film = {x + u[k].x, y + u[k].y};
        s.stratum = k;
        s.index = batch * layout.per_batch + k;
        Rng rng(o.seed, hash(x, y, s.index));
        visit(s, rng);
    }
}

/// Σ w·L and Σ w per pixel.
struct Accumulator {
    double L[3] = {0, 0, 0};
    double w = 0;
};

/// A whole-film buffer of Σ C·w/∫w, one per group of bands.
class SplatBuffer final : public SplatSink {
  public:
    SplatBuffer(int width, int height, const Filter &filter)
        : width_(width), height_(height), filter_(filter), inverse_integral_(1.0 / filter.integral()),
          sums_(static_cast<std::size_t>(width) * height * 3, 0.0) {}
    void add(Point2 film, const RGB &value) override {
        const int qx0 = std::max(0, static_cast<int>(std::ceil(film.x - 0.5 - filter_.radius)));
        const int qx1 = std::min(width_ - 1, static_cast<int>(std::floor(film.x - 0.5 + filter_.radius)));
        const int qy0 = std::max(0, static_cast<int>(std::ceil(film.y - 0.5 - filter_.radius)));
        const int qy1 = std::min(height_ - 1, static_cast<int>(std::floor(film.y - 0.5 + filter_.radius)));
        for (int qy = qy0; qy <= qy1; ++qy)
            for (int qx = qx0; qx <= qx1; ++qx) {
                const double w = filter_.weight(film.x - (qx + 0.5), film.y - (qy + 0.5)) * inverse_integral_;
                if (w == 0) continue;
                double *p = &sums_[(static_cast<std::size_t>(qy) * width_ + qx) * 3];
                p[0] += w * value.x, p[1] += w * value.y, p[2] += w * value.z;
            }
    }
    void clear() { std::fill(sums_.begin(), sums_.end(), 0.0); }
    double at(std::size_t pixel, int c) const { return sums_[pixel * 3 + c]; }

  private:
    int width_, height_;
    Filter filter_;
    double inverse_integral_;
    std::vector<double> sums_;
};
}  // namespace

void visit_pixel_samples(const FilmOptions &o, int x, int y, const std::function<void(const FilmSample &, Rng &)> &visit) {
    const BatchLayout layout = batch_layout(o);
    std::vector<Point2> u;
    struct Discard final : SplatSink {
        void add(Point2, const RGB &) override {}
    } discard;
    for (int b = 0; b < std::max(1, o.batches); ++b) pixel_batch(o, layout, x, y, b, u, o.splats ? &discard : nullptr, visit);
}

FilmResult render_film(const FilmOptions &o, const SampleFn &sample_fn) {
    const auto start = std::chrono::steady_clock::now();
    const int W = o.width, H = o.height;
    const BatchLayout layout = batch_layout(o);
    const bool timed = o.time_limit > 0;
    const int planned = timed ? 0 : std::max(1, o.batches);

    // Bands of rows, each with its own accumulators over its rows plus the filter's reach above
    // and below; merged band by band in a fixed order.
    constexpr int kBandRows = 4;
    const int halo = static_cast<int>(std::ceil(o.filter.radius + 0.5));
    const int bands = (H + kBandRows - 1) / kBandRows;
    auto band_first = [&](int b) { return std::max(0, b * kBandRows - halo); };
    auto band_last = [&](int b) { return std::min(H, (b + 1) * kBandRows + halo); };  // exclusive
    // Before allocating anything that grows with the image: the band accumulators, the batch
    // statistics, the output images, and the splat buffers.
    {
        const double pixels = static_cast<double>(W) * H;
        double band_rows = 0;  // Σ over the bands of the rows each accumulates
        for (int b = 0; b < bands; ++b) band_rows += band_last(b) - band_first(b);
        const double bytes = band_rows * W * sizeof(Accumulator) + pixels * (6 * sizeof(double) + 6 * sizeof(float)) +
                             (o.splats ? std::min(bands, 16) * pixels * 3 * sizeof(double) : 0.0);
        check_allocation(static_cast<std::size_t>(bytes), memory_budget(o.max_memory),
                         "a " + std::to_string(W) + " × " + std::to_string(H) + " film",
                         "lower --resolution, or raise --max-memory (GB)");
    }
    std::vector<std::vector<Accumulator>> band_sums(static_cast<std::size_t>(bands));
    // Splats: groups of consecutive bands, each group run by one task in band order, with one
    // splat buffer, summed group by group.
    const int groups = o.splats ? std::min(bands, 16) : bands;
    auto group_first_band = [&](int g) { return static_cast<int>(static_cast<long long>(g) * bands / groups); };
    std::vector<SplatBuffer> splat_buffers;
    if (o.splats)
        for (int g = 0; g < groups; ++g) splat_buffers.emplace_back(W, H, o.filter);

    // Welford's mean and M2 over the batch images, per pixel and channel.
    std::vector<double> mean(static_cast<std::size_t>(W) * H * 3, 0.0), m2(mean.size(), 0.0);

    tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
    Progress progress(o.label, timed ? 0 : static_cast<std::uint64_t>(planned) * bands, o.progress);
    progress.show_rate("samples", static_cast<double>(kBandRows) * W * layout.per_batch);
    int batch = 0;
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    // One batch's samples: the groups in parallel, each group's bands in order, each sample
    // splatted into every pixel of its band's accumulators whose centre the filter reaches.
    auto render_bands = [&](int this_batch) {
        tbb::parallel_for(0, groups, [&](int g) {
            SplatBuffer *splats = o.splats ? &splat_buffers[static_cast<std::size_t>(g)] : nullptr;
            if (splats) splats->clear();
            std::vector<Point2> u;
            for (int b = group_first_band(g); b < group_first_band(g + 1); ++b) {
                const int first = band_first(b), last = band_last(b);
                std::vector<Accumulator> &acc = band_sums[static_cast<std::size_t>(b)];
                acc.assign(static_cast<std::size_t>(last - first) * W, Accumulator{});
                auto add = [&](const FilmSample &s, Rng &rng) {
                    const RGB L = sample_fn(s, rng);
                    if (!std::isfinite(L.x) || !std::isfinite(L.y) || !std::isfinite(L.z)) throw_non_finite(s, L, "radiance");
                    const int qx0 = std::max(0, static_cast<int>(std::ceil(s.film.x - 0.5 - o.filter.radius)));
                    const int qx1 = std::min(W - 1, static_cast<int>(std::floor(s.film.x - 0.5 + o.filter.radius)));
                    const int qy0 = std::max(first, static_cast<int>(std::ceil(s.film.y - 0.5 - o.filter.radius)));
                    const int qy1 = std::min(last - 1, static_cast<int>(std::floor(s.film.y - 0.5 + o.filter.radius)));
                    for (int qy = qy0; qy <= qy1; ++qy)
                        for (int qx = qx0; qx <= qx1; ++qx) {
                            const double w = o.filter.weight(s.film.x - (qx + 0.5), s.film.y - (qy + 0.5));
                            if (w == 0) continue;
                            Accumulator &a = acc[static_cast<std::size_t>(qy - first) * W + qx];
                            a.L[0] += w * L.x, a.L[1] += w * L.y, a.L[2] += w * L.z;
                            a.w += w;
                        }
                };
                for (int y = b * kBandRows; y < std::min(H, (b + 1) * kBandRows); ++y)
                    for (int x = 0; x < W; ++x) pixel_batch(o, layout, x, y, this_batch, u, splats, add);
                progress.advance();
            }
        }, tbb::simple_partitioner());
    };
    // Each pixel sums the bands that reach it, in band order, and the splats, in group order,
    // and the batch image joins the statistics.
    auto merge_batch = [&](int this_batch) {
        const double n = this_batch + 1;
        const double per_splat = 1.0 / (static_cast<double>(W) * H * layout.per_batch);
        tbb::parallel_for(0, H, [&](int y) {
            const int b0 = std::max(0, (y - halo) / kBandRows), b1 = std::min(bands - 1, (y + halo) / kBandRows);
            for (int x = 0; x < W; ++x) {
                Accumulator sum;
                for (int b = b0; b <= b1; ++b) {
                    if (y < band_first(b) || y >= band_last(b)) continue;
                    const Accumulator &a = band_sums[static_cast<std::size_t>(b)][static_cast<std::size_t>(y - band_first(b)) * W + x];
                    for (int c = 0; c < 3; ++c) sum.L[c] += a.L[c];
                    sum.w += a.w;
                }
                const std::size_t pixel = static_cast<std::size_t>(y) * W + x;
                double splat[3] = {0, 0, 0};
                for (const SplatBuffer &buffer : splat_buffers)
                    for (int c = 0; c < 3; ++c) splat[c] += buffer.at(pixel, c);
                for (int c = 0; c < 3; ++c) {
                    const std::size_t i = pixel * 3 + c;
                    const double value = (sum.w > 0 ? sum.L[c] / sum.w : 0.0) + splat[c] * per_splat;
                    const double delta = value - mean[i];
                    mean[i] += delta / n;
                    m2[i] += delta * (value - mean[i]);
                }
            }
        });
    };

    bool partial = false;
    while (timed ? (batch < 2 || elapsed() < o.time_limit) : batch < planned) {
        try {
            arena.execute([&] {
                render_bands(batch);
                merge_batch(batch);
            });
        } catch (const Interrupted &) {
            if (!o.keep_partial || batch == 0) throw;
            partial = true;  // this batch is dropped whole; the ones before it stand
            break;
        }
        ++batch;
    }
    progress.finish();

    FilmResult r;
    r.batches = batch;
    r.partial = partial;
    r.spp = batch * layout.per_batch;
    r.image = Image(W, H, 3);
    for (std::size_t i = 0; i < mean.size(); ++i) r.image.pixels[i] = static_cast<float>(mean[i]);
    if (batch >= 2) {
        r.variance = Image(W, H, 3);
        for (std::size_t i = 0; i < m2.size(); ++i) r.variance.pixels[i] = static_cast<float>(m2[i] / (static_cast<double>(batch) * (batch - 1)));
    }
    r.seconds = elapsed();
    return r;
}

Image with_variance_channels(const FilmResult &r) {
    if (r.variance.width == 0) return r.image;
    Image out(r.image.width, r.image.height, 6);
    for (std::size_t p = 0; p < r.image.pixels.size() / 3; ++p)
        for (int c = 0; c < 3; ++c) {
            out.pixels[p * 6 + c] = r.image.pixels[p * 3 + c];
            out.pixels[p * 6 + 3 + c] = r.variance.pixels[p * 3 + c];
        }
    out.channel_names = {"R", "G", "B", "variance.R", "variance.G", "variance.B"};
    return out;
}

}  // namespace lambert
