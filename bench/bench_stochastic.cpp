// Stochastic radiosity at scale: time to a relative RMS error of 1 % and 0.1 %, peak memory,
// and ray throughput over raw Embree's on the same machine in the same run, on the scenes of
// bench_hierarchical (bench_scenes.h: the furnished room of 10³ … 10⁶ triangles, and with
// --bunny the Stanford bunny in it), the faces as patches, all cores.
//
// Per scene and method: runs of R, 2R, 4R, … rays (R = --base, 64, per patch; 8 batches each, the CLI's defaults) and a
// reference run of --reference-factor × the largest, on another seed. The error of a run is
// its relative RMS difference from the reference (area-weighted over patches and channels) with
// the reference's own noise taken out, sqrt(d² − σ_ref²) (the runs are independent); it is
// printed beside the run's own error estimate. The fitted law error = a · rays^(−½) gives the
// rays, and the measured ray rate the time, to 1 % and 0.1 % ("run" where a run reached it,
// "fit" where extrapolated). Raw Embree: rtcIntersect1 on random rays between surface points
// of the same mesh (ray_throughput.h), on all cores, timed just before and after each run (the
// run's ratio is against the mean of the two: this machine's speed drifts over seconds).
// Usage: bench_stochastic [--quick] [--min N] [--max N] [--bunny FILE] [--method M] [--runs K] [--base R]
//                         [--reference-factor F] [--incremental-share S] [--regular-iterations K] [--json FILE]
// (the last two set stochastic Jacobi's split of each batch, for tuning them).
#include "bench/bench_scenes.h"
#include "bench/ray_throughput.h"
#include "core/memory.h"
#include "core/ray_scene.h"
#include "meshing/patch_mesh.h"
#include "radiosity/stochastic.h"

#include <malloc.h>
#include <nlohmann/json.hpp>
#include <tbb/info.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

using namespace lambert;

namespace {

struct Run {
    std::uint64_t rays = 0;
    double seconds = 0, rays_per_second = 0, embree_rays_per_second = 0, error = 0, error_estimate = 0;
    std::size_t peak_bytes = 0;
};

struct Case {
    std::string family, scene, method;
    std::size_t triangles = 0, patches = 0;
    double embree_rays_per_second = 0, ratio = 0, lost_share = 0;
    double reference_error = 0;
    std::uint64_t reference_rays = 0;
    std::vector<Run> runs;
    double a = 0;  // error = a / sqrt(rays)
    struct Target {
        double error = 0, rays = 0, seconds = 0;
        bool measured = false;
    };
    std::vector<Target> targets;
};

double g_incremental_share = radiosity::StochasticOptions{}.incremental_share;
int g_regular_iterations = radiosity::StochasticOptions{}.regular_iterations;

radiosity::StochasticSolution solve(const PatchMesh &mesh, const RayScene &rays, const std::string &method, std::uint64_t count,
                                    std::uint64_t seed) {
    radiosity::StochasticOptions o;
    o.incremental_share = g_incremental_share;
    o.regular_iterations = g_regular_iterations;
    o.method = method;
    o.rays = count;
    o.seed = seed;
    o.progress = false;
    malloc_trim(0);
    return radiosity::solve_stochastic(mesh, rays, o);
}

std::uint64_t g_base_per_patch = 64;  // the first run's rays per patch

Case run_case(const std::string &family, const Scene &scene, const std::string &method, int run_count, double reference_factor) {
    Case c;
    c.family = family, c.scene = scene.name, c.method = method;
    for (const Surface &s : scene.surfaces) c.triangles += s.faces.size();
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = HUGE_VAL});  // the faces as patches
    c.patches = mesh.radiating_patches;
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    const int threads = tbb::info::default_concurrency();
    const auto segments = bench::random_segments(mesh, 1'000'000, 1);
    // This machine's speed drifts over seconds: raw Embree is timed just before and after each
    // run, and the run's rate is set against the mean of the two.
    auto raw = [&] { return bench::intersect_throughput(rays, segments, threads, 1).rays_per_second; };
    std::vector<double> raw_rates{raw()};
    // Runs of R·2^k rays, R = --base per patch (64; at least 2²² rays), then the reference.
    const std::uint64_t base = std::max<std::uint64_t>(g_base_per_patch * mesh.radiating_patches, 1ull << 22);
    std::vector<radiosity::StochasticSolution> solutions;
    for (int k = 0; k < run_count; ++k) {
        solutions.push_back(solve(mesh, rays, method, base << k, 1));
        raw_rates.push_back(raw());
    }
    const auto reference_rays = static_cast<std::uint64_t>(reference_factor * double(base << (run_count - 1)));
    const radiosity::StochasticSolution reference = solve(mesh, rays, method, reference_rays, 1'000'003);
    c.reference_rays = reference.rays;
    c.reference_error = reference.error_estimate;
    c.lost_share = reference.lost_share;
    double sum_log = 0, rate = 0, ratio = 0;
    for (std::size_t k = 0; k < solutions.size(); ++k) {
        const radiosity::StochasticSolution &s = solutions[k];
        Run r;
        r.embree_rays_per_second = 0.5 * (raw_rates[k] + raw_rates[k + 1]);
        r.rays = s.rays;
        r.seconds = s.record.seconds;
        r.rays_per_second = double(s.rays) / s.record.seconds;
        const double d = radiosity::relative_rms_difference(mesh, s.B, reference.B);
        r.error = std::sqrt(std::max(0.0, d * d - reference.error_estimate * reference.error_estimate));
        r.error_estimate = s.error_estimate;
        r.peak_bytes = s.peak_bytes;
        c.runs.push_back(r);
        sum_log += std::log(r.error) + 0.5 * std::log(double(r.rays));
        rate += r.rays_per_second / double(solutions.size());
        ratio += r.rays_per_second / r.embree_rays_per_second / double(solutions.size());
    }
    c.a = std::exp(sum_log / double(c.runs.size()));
    c.ratio = ratio;
    for (double x : raw_rates) c.embree_rays_per_second += x / double(raw_rates.size());
    for (const double target : {1e-2, 1e-3}) {
        Case::Target t;
        t.error = target;
        t.rays = (c.a / target) * (c.a / target);
        t.seconds = t.rays / rate;
        for (const Run &r : c.runs)
            if (r.error <= target) {
                t.measured = true, t.rays = double(r.rays), t.seconds = r.seconds;
                break;
            }
        c.targets.push_back(t);
    }
    return c;
}

void print_case(const Case &c) {
    std::printf("\n%s (%s): %zu triangles, %zu patches; raw Embree %.3g M rays/s; rays lost %.3g%%\n", c.scene.c_str(), c.method.c_str(),
                c.triangles, c.patches, 1e-6 * c.embree_rays_per_second, 100 * c.lost_share);
    std::printf("  %12s %9s %10s %9s %11s %11s %9s\n", "rays", "seconds", "M rays/s", "/ Embree", "rel. error", "estimated", "peak MB");
    for (const Run &r : c.runs)
        std::printf("  %12.4g %9.2f %10.3g %9.2f %11.3g %11.3g %9.0f\n", double(r.rays), r.seconds, 1e-6 * r.rays_per_second,
                    r.rays_per_second / r.embree_rays_per_second, r.error, r.error_estimate, 1e-6 * double(r.peak_bytes));
    std::printf("  throughput over raw Embree (mean of the runs): %.2f\n", c.ratio);
    std::printf("  reference: %.4g rays, its estimated error %.3g; fit: error = %.3g / sqrt(rays)\n", double(c.reference_rays),
                c.reference_error, c.a);
    for (const Case::Target &t : c.targets)
        std::printf("  to %g%%: %.3g rays, %.1f s (%s)\n", 100 * t.error, t.rays, t.seconds, t.measured ? "run" : "fit");
}

nlohmann::json to_json(const Case &c) {
    nlohmann::json j = {{"family", c.family},
                        {"scene", c.scene},
                        {"method", c.method},
                        {"triangles", c.triangles},
                        {"patches", c.patches},
                        {"embree_rays_per_second", c.embree_rays_per_second},
                        {"throughput_ratio", c.ratio},
                        {"lost_share", c.lost_share},
                        {"reference", {{"rays", c.reference_rays}, {"error_estimate", c.reference_error}}},
                        {"fit_a", c.a}};
    for (const Run &r : c.runs)
        j["runs"].push_back({{"rays", r.rays}, {"seconds", r.seconds}, {"rays_per_second", r.rays_per_second},
                             {"embree_rays_per_second", r.embree_rays_per_second}, {"error", r.error},
                             {"error_estimate", r.error_estimate}, {"peak_bytes", r.peak_bytes}});
    for (const Case::Target &t : c.targets)
        j["targets"].push_back({{"error", t.error}, {"rays", t.rays}, {"seconds", t.seconds}, {"from", t.measured ? "run" : "fit"}});
    return j;
}

}  // namespace

int main(int argc, char **argv) {
    std::size_t min_triangles = 0, max_triangles = 1'000'000;
    std::string json_path = "bench_stochastic.json", bunny_path;
    std::vector<std::string> methods = {"stochastic-jacobi", "random-walk"};
    int runs = 3;
    double reference_factor = 4;
    for (int k = 1; k < argc; ++k) {
        if (!std::strcmp(argv[k], "--quick")) max_triangles = 30'000, runs = 2;
        else if (!std::strcmp(argv[k], "--max") && k + 1 < argc) max_triangles = std::strtoull(argv[++k], nullptr, 10);
        else if (!std::strcmp(argv[k], "--min") && k + 1 < argc) min_triangles = std::strtoull(argv[++k], nullptr, 10);
        else if (!std::strcmp(argv[k], "--bunny") && k + 1 < argc) bunny_path = argv[++k];
        else if (!std::strcmp(argv[k], "--method") && k + 1 < argc) methods = {argv[++k]};
        else if (!std::strcmp(argv[k], "--runs") && k + 1 < argc) runs = std::max(1, std::atoi(argv[++k]));
        else if (!std::strcmp(argv[k], "--base") && k + 1 < argc) g_base_per_patch = std::max(1ull, std::strtoull(argv[++k], nullptr, 10));
        else if (!std::strcmp(argv[k], "--reference-factor") && k + 1 < argc) reference_factor = std::atof(argv[++k]);
        else if (!std::strcmp(argv[k], "--json") && k + 1 < argc) json_path = argv[++k];
        else if (!std::strcmp(argv[k], "--incremental-share") && k + 1 < argc) g_incremental_share = std::atof(argv[++k]);
        else if (!std::strcmp(argv[k], "--regular-iterations") && k + 1 < argc) g_regular_iterations = std::atoi(argv[++k]);
        else {
            std::fprintf(stderr, "usage: bench_stochastic [--quick] [--min N] [--max N] [--bunny FILE] [--method M] [--runs K] [--base R] "
                                 "[--reference-factor F] [--incremental-share S] [--regular-iterations K] [--json FILE]\n");
            return 2;
        }
    }
    nlohmann::json out;
    out["note"] = "error = relative RMS (area-weighted) against a reference run on another seed, its own noise taken out; "
                  "targets from the runs, or from the fit error = a / sqrt(rays) and the measured ray rate; ratio = the solver's rays/s over "
                  "raw rtcIntersect1 on random rays of the same mesh, all cores";
    auto run_scene = [&](const std::string &family, const Scene &scene) {
        for (const std::string &method : methods) {
            const Case c = run_case(family, scene, method, runs, reference_factor);
            print_case(c);
            std::fflush(stdout);
            out[family].push_back(to_json(c));
        }
    };
    for (const std::size_t n : {1'000, 10'000, 100'000, 1'000'000})
        if (n >= min_triangles && n <= max_triangles) run_scene("room", bench::room_scene(n));
    if (!bunny_path.empty()) {
        const std::vector<Polygon> bunny = bench::read_bunny(bunny_path);
        for (int splits = 0; splits <= 4; ++splits) {
            const Scene scene = bench::bunny_scene(bunny, splits);
            std::size_t n = 0;
            for (const Surface &s : scene.surfaces) n += s.faces.size();
            if (n >= min_triangles && n <= max_triangles + max_triangles / 3) run_scene("bunny", scene);
        }
    }
    std::ofstream(json_path) << out.dump(2) << "\n";
    std::printf("wrote %s\n", json_path.c_str());
    return 0;
}
