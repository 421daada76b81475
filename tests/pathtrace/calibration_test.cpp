// Are the path tracer's error bars honest? For each integrator, on the furnace box (every face
// emits and reflects: emitters meet receivers at every edge), the Cornell box and the faceted
// sphere, the same estimate is repeated over seeds, and the spread of the estimates over seeds
// is set against the standard errors the runs report (their ratio should be 1), per patch and
// per pixel; in the furnaces, whose answer is known, the z-scores against it are checked against
// the t distribution that the batch count implies.
#include "meshing/patch_mesh.h"
#include "pathtrace/render.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace lambert;
using namespace lambert::pathtrace;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Scenario {
    Scene scene;
    PatchMesh mesh;
    std::unique_ptr<TraceScene> trace;
    Scenario(const std::string &name, double max_edge) : scene(load_scene(name)), mesh(mesh_scene(scene, {.max_edge = max_edge})) {
        trace = std::make_unique<TraceScene>(mesh);
    }
};

/// sqrt(Σ spread² / Σ mean σ²) over every estimate (patch or pixel, channel 0): the spread of K
/// seeds' estimates (sample variance over seeds) against the variance the runs report.
struct Calibration {
    double ratio = 0;
    std::size_t estimates = 0;
};

template <class Run>
Calibration calibrate(int seeds, Run &&run) {
    std::vector<std::vector<double>> values, variances;
    for (int s = 0; s < seeds; ++s) {
        auto [v, var] = run(static_cast<std::uint64_t>(s + 1));
        values.push_back(std::move(v));
        variances.push_back(std::move(var));
    }
    const std::size_t n = values[0].size();
    double spread = 0, reported = 0;
    for (std::size_t i = 0; i < n; ++i) {
        double mean = 0, var = 0;
        for (int s = 0; s < seeds; ++s) mean += values[s][i], var += variances[s][i];
        mean /= seeds;
        double ss = 0;
        for (int s = 0; s < seeds; ++s) ss += (values[s][i] - mean) * (values[s][i] - mean);
        spread += ss / (seeds - 1);
        reported += var / seeds;
    }
    return {std::sqrt(spread / reported), n};
}

Calibration patch_calibration(const Scenario &sc, Integrator integrator, int samples, int seeds) {
    return calibrate(seeds, [&](std::uint64_t seed) {
        PatchEstimateOptions o;
        o.integrator.integrator = integrator;
        o.samples = samples;
        o.seed = seed;
        o.progress = false;
        std::vector<double> v, var;
        for (const PatchEstimate &e : patch_estimates(*sc.trace, o)) v.push_back(e.B.x), var.push_back(e.stderr_.x * e.stderr_.x);
        return std::pair{v, var};
    });
}

FilmResult image(const Scenario &sc, Integrator integrator, int size, int spp, int batches, std::uint64_t seed) {
    RenderOptions o;
    o.integrator.integrator = integrator;
    o.film.width = o.film.height = size;
    o.film.spp = spp;
    o.film.batches = batches;
    o.film.seed = seed;
    o.film.progress = false;
    return render(*sc.trace, *sc.scene.camera, o).film;
}

Calibration pixel_calibration(const Scenario &sc, Integrator integrator, int size, int spp, int batches, int seeds) {
    return calibrate(seeds, [&](std::uint64_t seed) {
        const FilmResult r = image(sc, integrator, size, spp, batches, seed);
        std::vector<double> v, var;
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) v.push_back(r.image.at(x, y, 0)), var.push_back(r.variance.at(x, y, 0));
        return std::pair{v, var};
    });
}

/// z = (estimate − truth) / σ over every estimate of a furnace: their standard deviation and
/// the share beyond 3.
struct ZScores {
    double sd = 0, beyond3 = 0;
    std::size_t n = 0;
};
ZScores z_scores(const std::vector<double> &values, const std::vector<double> &variances, double truth) {
    ZScores z;
    double ss = 0;
    for (std::size_t i = 0; i < values.size(); ++i) {
        if (!(variances[i] > 0)) continue;
        const double zi = (values[i] - truth) / std::sqrt(variances[i]);
        ss += zi * zi;
        z.beyond3 += std::abs(zi) > 3;
        ++z.n;
    }
    z.sd = std::sqrt(ss / z.n);
    z.beyond3 /= z.n;
    return z;
}

const Integrator kBounded[] = {Integrator::path_mis, Integrator::naive, Integrator::bdpt};
const Integrator kAll[] = {Integrator::path, Integrator::path_mis, Integrator::naive, Integrator::bdpt};

/// The integrators whose weights are bounded on this scene: all four where no emitter touches a
/// receiver that faces it, the three others where one does (`path` is then warned about).
std::vector<Integrator> calibrated(const Scenario &sc) {
    if (touching_emitters(sc.mesh).empty()) return {std::begin(kAll), std::end(kAll)};
    return {std::begin(kBounded), std::end(kBounded)};
}

Scene scene_from_json(const std::string &text) { return parse_scene_json(text, "test scene", "."); }

/// A lamp (an emitting box) on a floor, resting on it or `gap` above it.
std::string lamp_on_floor(double gap) {
    return R"({"surfaces": [
      {"name": "floor", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0, 0, 0], "edge1": [0, 0, 4], "edge2": [4, 0, 0]},
      {"name": "lamp", "material": {"rho": 0.3, "E": 10}, "type": "box", "min": [1.5, )" +
           std::to_string(gap) + R"(, 1.5], "max": [2.5, 1, 2.5]}]})";
}

}  // namespace

TEST_CASE("calibration: emitters touching receivers that face them are found, and only those", "[pathtrace]") {
    const Scenario furnace("furnace_box", 0.5), cornell("cornell", 100.0), sphere("sphere_interior", kInf);
    // Every face of the box emits and reflects, and meets its four neighbours at concave edges.
    CHECK(touching_emitters(furnace.mesh).size() == 24);
    // The Cornell box's light is coplanar with the ceiling it is cut from, and touches nothing else.
    CHECK(touching_emitters(cornell.mesh).empty());
    // The faceted sphere's facets meet at 7.5°: the one surface touches itself.
    REQUIRE(touching_emitters(sphere.mesh).size() == 1);
    // A lamp resting on a floor shares no vertex with it (its corners lie inside the floor's face);
    // raised by a millimetre it touches nothing. Its top and the floor's far side face away.
    const Scene resting = scene_from_json(lamp_on_floor(0)), raised = scene_from_json(lamp_on_floor(1e-3));
    const PatchMesh on = mesh_scene(resting, {.max_edge = 0.5}), off = mesh_scene(raised, {.max_edge = 0.5});
    const auto pairs = touching_emitters(on);
    REQUIRE(pairs.size() == 1);
    CHECK(on.surfaces[pairs[0].emitter].name == "lamp");
    CHECK(on.surfaces[pairs[0].receiver].name == "floor");
    CHECK(touching_emitters(off).empty());
    // The warning: for `path` only, naming the surfaces and the integrator to use.
    const std::string w = variance_warning(Integrator::path, on);
    CHECK(w.find("floor with lamp") != std::string::npos);
    CHECK(w.find("path-mis") != std::string::npos);
    for (const Integrator i : kBounded) CHECK(variance_warning(i, on).empty());
    CHECK(variance_warning(Integrator::path, off).empty());
}

// Over 16 seeds the spread of each patch's estimate (its sample variance over the seeds) should
// be, on average, the variance the runs report: the ratio sqrt(Σ spread² / Σ reported σ²) over
// the patches is 1 up to its own noise, a few percent here. A σ that missed the tail of the
// estimator (infinite variance) or a correlation the estimate ignores would show.
TEST_CASE("calibration: over seeds, patch estimates spread as their standard errors say", "[pathtrace]") {
    for (const auto &[name, h] : {std::pair{"furnace_box", 0.25}, {"cornell", 100.0}, {"sphere_interior", kInf}}) {
        const Scenario sc(name, h);
        for (const Integrator i : calibrated(sc)) {
            const Calibration c = patch_calibration(sc, i, 256, 16);
            INFO(name << ", " << integrator_name(i) << ": spread over seeds / reported sigma = " << c.ratio << " over " << c.estimates << " patches");
            CHECK(c.ratio > 0.85);
            CHECK(c.ratio < 1.15);
        }
    }
}

// The same for pixels (32 × 32 at 64 spp in 8 batches, the pathtrace defaults but the size), over
// 32 seeds: a few pixels at the light's edges carry most of the variance, so fewer seeds leave the
// ratio noisy (8 seeds gave 1.115 on the Cornell box, 16 gave 1.084, 32 gave 1.042).
TEST_CASE("calibration: over seeds, pixels spread as their variances say", "[pathtrace]") {
    for (const auto &[name, h] : {std::pair{"furnace_box", kInf}, {"cornell", kInf}, {"sphere_interior", kInf}}) {
        const Scenario sc(name, h);
        for (const Integrator i : calibrated(sc)) {
            const Calibration c = pixel_calibration(sc, i, 32, 64, 8, 32);
            INFO(name << ", " << integrator_name(i) << ": spread over seeds / reported sigma = " << c.ratio << " over " << c.estimates << " pixels");
            CHECK(c.ratio > 0.85);
            CHECK(c.ratio < 1.15);
        }
    }
}

// In the furnaces L = 2/π and B = 2 everywhere, so each estimate's z = (estimate − truth)/σ is
// known. A patch's σ comes from its 1024 samples: z is nearly normal, sd 1. A pixel's from its
// 8 batches: z follows Student's t with 7 degrees of freedom, sd sqrt(7/5) = 1.183, 2.0 % beyond
// 3. Their measured spreads must be those within 15 %.
TEST_CASE("calibration: z-scores against the furnaces' exact values follow the distributions the samples imply", "[pathtrace]") {
    const double sd_t7 = std::sqrt(7.0 / 5.0);
    for (const char *name : {"furnace_box", "sphere_interior"}) {
        const Scenario sc(name, 0.125);
        for (const Integrator i : calibrated(sc)) {
            PatchEstimateOptions o;
            o.integrator.integrator = i;
            o.samples = 1024;
            o.progress = false;
            std::vector<double> v, var, pv, pvar;
            for (const PatchEstimate &e : patch_estimates(*sc.trace, o)) v.push_back(e.B.x), var.push_back(e.stderr_.x * e.stderr_.x);
            const FilmResult r = image(sc, i, 64, 64, 8, 1);
            for (std::size_t k = 0; k < r.image.pixels.size(); k += 3) pv.push_back(r.image.pixels[k]), pvar.push_back(r.variance.pixels[k]);
            const ZScores zp = z_scores(v, var, 2.0), zq = z_scores(pv, pvar, 2.0 / kPi);
            INFO(name << ", " << integrator_name(i) << ": patches sd(z) " << zp.sd << " over " << zp.n << ", " << zp.beyond3
                      << " beyond 3; pixels sd(z) " << zq.sd << " (t7: " << sd_t7 << ") over " << zq.n << ", " << zq.beyond3 << " beyond 3 (t7: 0.020)");
            CHECK(zp.sd > 0.85);
            CHECK(zp.sd < 1.15);
            CHECK(zq.sd / sd_t7 > 0.85);
            CHECK(zq.sd / sd_t7 < 1.15);
        }
    }
}

// What the `path` integrator does in the furnace box, where its light sample's variance is
// infinite, so that the warning is not for nothing: its patch z-scores spread far more than a
// normal's (measured: sd 1.42, 3.9 % beyond 3; B up to 4.08 where the truth is 2).
TEST_CASE("calibration: where emitters touch receivers, path's error bars fail as its warning says", "[pathtrace]") {
    const Scenario sc("furnace_box", 0.125);
    PatchEstimateOptions o;
    o.integrator.integrator = Integrator::path;
    o.samples = 1024;
    o.progress = false;
    std::vector<double> v, var;
    for (const PatchEstimate &e : patch_estimates(*sc.trace, o)) v.push_back(e.B.x), var.push_back(e.stderr_.x * e.stderr_.x);
    const ZScores z = z_scores(v, var, 2.0);
    INFO("path, furnace box: patches sd(z) " << z.sd << ", " << z.beyond3 << " beyond 3");
    CHECK(z.sd > 1.2);
    CHECK(!variance_warning(Integrator::path, sc.mesh).empty());
}
