// Hierarchical radiosity at scale: time, peak memory, links and nodes against the number of
// input triangles, on the scenes of bench_scenes.h (deterministic, no files):
//  1. "room": a room 8 × 6 × 3 m lit by two ceiling panels, with K ≈ √N / 4 objects on a grid
//     over its floor (spheres, tables on four legs, cabinets, columns), every surface
//     tessellated into triangles, a quarter of them the room's shell: N = 10³ … 10⁶.
//  2. "bunny" (with --bunny FILE, the Stanford bunny as bench/fetch_bunny.sh writes it): the
//     scan 1.2 m tall in the same room, each triangle split 1 → 4 at its edges' midpoints
//     0 … 4 times (3,674 … 940,544 triangles), the shell a third as many.
// Each case is solved with `lambert radiosity`'s defaults for --solver hierarchical (ε = 3e-2,
// min area 1e-4 of the radiating area, the faces as input patches) on all cores; the time
// counts meshing, the ray scene and the solve. Up to --dense-max patches (default 16,000) the
// dense path (`hybrid` form factors, `direct` LU) runs on the same mesh in the same run, for
// its time and memory and the hierarchy's difference from it (relative RMS over the patches,
// area-weighted), as solved and with its elements held to the input patches ("unsplit": the
// links' error alone, where the first also holds the dense solve's coarser discretisation). Peak memory is the process's resident peak, reset before each case.
// Prints the tables and the fitted slope of log time against log N, and writes JSON.
// Usage: bench_hierarchical [--quick] [--min N] [--max N] [--dense-max N] [--bunny FILE] [--epsilon E] [--dense-samples N]
//                           [--json FILE]
#include "bench/bench_scenes.h"
#include "core/memory.h"
#include "core/ray_scene.h"
#include "formfactor/formfactor.h"
#include "meshing/patch_mesh.h"
#include "meshing/scene.h"
#include "radiosity/hierarchical.h"
#include "radiosity/radiosity.h"

#include <malloc.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

using namespace lambert;
using bench::bunny_scene, bench::read_bunny, bench::room_scene;

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Case {
    std::string family;
    std::size_t triangles = 0, patches = 0, leaves = 0, links = 0, nodes = 0;
    std::size_t element_links = 0, partial = 0, sweeps = 0;
    int passes = 0;
    double seconds = 0, mesh_seconds = 0, solve_seconds = 0, error_estimate = 0;
    std::size_t peak_bytes = 0;
    // The dense path on the same mesh, where run.
    bool dense = false;
    double dense_seconds = 0, dense_ff_seconds = 0, dense_difference = 0, dense_difference_unsplit = 0;
    std::size_t dense_peak_bytes = 0;
};

double g_epsilon = radiosity::HierarchicalOptions{}.epsilon;
int g_dense_samples = 0;  // hybrid's shadow rays per Gauss point; 0: its default

/// Hands the heap that earlier cases freed back to the system, then starts the resident peak
/// over: without the first, a small case after a large one reads the large one's heap.
void reset_peak() {
    malloc_trim(0);
    reset_peak_resident();
}

Case run_case(const std::string &family, const Scene &scene, std::size_t dense_max) {
    Case c;
    c.family = family;
    for (const Surface &s : scene.surfaces) c.triangles += s.faces.size();
    reset_peak();
    const auto start = Clock::now();
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = HUGE_VAL});
    c.mesh_seconds = seconds_since(start);
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    radiosity::HierarchicalOptions o;
    o.progress = false;
    o.epsilon = g_epsilon;
    const radiosity::HierarchicalSolution s = radiosity::solve_hierarchical(mesh, rays, o);
    c.seconds = seconds_since(start);
    c.solve_seconds = s.record.seconds;
    c.peak_bytes = peak_resident_bytes();
    c.patches = mesh.radiating_patches;
    c.leaves = s.stats.leaves;
    c.links = s.stats.links;
    c.nodes = s.stats.nodes;
    c.element_links = s.stats.element_links;
    c.partial = s.stats.partial;
    c.sweeps = static_cast<std::size_t>(s.record.iterations);
    c.passes = s.stats.passes;
    c.error_estimate = s.stats.error_estimate;
    if (c.patches <= dense_max) {
        reset_peak();
        const auto t = Clock::now();
        formfactor::Options fo;
        fo.progress = false;
        fo.samples = g_dense_samples;
        const formfactor::FormFactors F = formfactor::compute(mesh, rays, fo);
        c.dense_ff_seconds = seconds_since(t);
        radiosity::Options so;
        so.solver = "direct";
        const radiosity::Solution dense = radiosity::solve(radiosity::make_system(mesh, F), so);
        c.dense_seconds = seconds_since(t) + c.mesh_seconds;
        c.dense_peak_bytes = peak_resident_bytes();
        c.dense_difference = radiosity::relative_rms_difference(mesh, s.patch_B, dense.B);
        c.dense = true;
        // The same comparison with the hierarchy's elements held to the input patches (no split
        // below them): the links' error alone, without the dense solve's coarser discretisation.
        radiosity::HierarchicalOptions same = o;
        same.min_area = HUGE_VAL;
        c.dense_difference_unsplit = radiosity::relative_rms_difference(mesh, radiosity::solve_hierarchical(mesh, rays, same).patch_B, dense.B);
    }
    return c;
}

void print_header() {
    std::printf("%-6s %9s %9s %9s %10s %6s %7s %10s %6s %6s %9s %10s %9s | %9s %10s %9s %9s\n", "scene", "triangles", "leaves", "links",
                "links/leaf", "EE %", "part. %", "nodes", "passes", "sweeps", "seconds", "peak", "estimate", "dense s", "dense peak", "rel RMS",
                "unsplit");
}

void print_case(const Case &c) {
    std::printf("%-6s %9zu %9zu %9zu %10.1f %6.1f %7.1f %10zu %6d %6zu %9.2f %10s %9.3g", c.family.c_str(), c.triangles, c.leaves, c.links,
                double(c.links) / double(c.leaves), 100.0 * double(c.element_links) / double(c.links), 100.0 * double(c.partial) / double(c.links),
                c.nodes, c.passes, c.sweeps, c.seconds, format_bytes(double(c.peak_bytes)).c_str(), c.error_estimate);
    if (c.dense)
        std::printf(" | %9.1f %10s %9.2e %9.2e\n", c.dense_seconds, format_bytes(double(c.dense_peak_bytes)).c_str(), c.dense_difference,
                    c.dense_difference_unsplit);
    else std::printf(" |\n");
    std::fflush(stdout);
}

/// Least-squares slope of log seconds against log triangles over the cases with at least `from` triangles.
double slope(const std::vector<Case> &cases, std::size_t from) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (const Case &c : cases) {
        if (c.triangles < from) continue;
        const double x = std::log(double(c.triangles)), y = std::log(c.seconds);
        sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
    }
    return n < 2 ? std::nan("") : (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

nlohmann::json to_json(const Case &c) {
    nlohmann::json j = {{"triangles", c.triangles}, {"patches", c.patches},        {"leaves", c.leaves},
                        {"links", c.links},         {"element_links", c.element_links}, {"partly_visible_links", c.partial},
                        {"nodes", c.nodes},         {"passes", c.passes},          {"sweeps", c.sweeps},
                        {"seconds", c.seconds},     {"mesh_seconds", c.mesh_seconds}, {"solve_seconds", c.solve_seconds},
                        {"peak_bytes", c.peak_bytes}, {"error_estimate", c.error_estimate}};
    if (c.dense)
        j["dense"] = {{"seconds", c.dense_seconds}, {"form_factor_seconds", c.dense_ff_seconds}, {"peak_bytes", c.dense_peak_bytes},
                      {"relative_rms_difference", c.dense_difference}, {"relative_rms_difference_unsplit", c.dense_difference_unsplit}};
    return j;
}

/// The family's figures: the cases, the slopes, the targets of 10⁵ and 10⁶ triangles.
nlohmann::json summarise(const std::string &family, const std::vector<Case> &cases) {
    const double all = slope(cases, 0), large = slope(cases, 10'000);
    std::printf("%s: slope of log time against log triangles %.3f (all sizes), %.3f (10^4 triangles and more); target <= 1.2\n",
                family.c_str(), all, large);
    nlohmann::json j;
    for (const Case &c : cases) j["cases"].push_back(to_json(c));
    j["slope"] = all;
    j["slope_from_1e4"] = large;
    for (const Case &c : cases) {
        const bool e5 = c.triangles >= 90'000 && c.triangles <= 110'000, e6 = c.triangles >= 900'000 && c.triangles <= 1'100'000;
        if (!e5 && !e6) continue;
        const double limit_s = e5 ? 60 : 600, limit_bytes = e5 ? 2e9 : 8e9;
        const bool met = c.seconds < limit_s && double(c.peak_bytes) < limit_bytes;
        std::printf("%s: %zu triangles in %.1f s and %s (target: under %.0f s and %.0f GB): %s\n", family.c_str(), c.triangles, c.seconds,
                    format_bytes(double(c.peak_bytes)).c_str(), limit_s, limit_bytes * 1e-9, met ? "met" : "NOT met");
        j[e5 ? "target_1e5" : "target_1e6"] = {{"triangles", c.triangles}, {"seconds", c.seconds}, {"peak_bytes", c.peak_bytes}, {"met", met}};
    }
    return j;
}
}  // namespace

int main(int argc, char **argv) {
    bool quick = false;
    std::size_t min_triangles = 0, max_triangles = 1'000'000, dense_max = 16'000;
    std::string json_path = "bench_hierarchical.json", bunny_path;
    for (int k = 1; k < argc; ++k) {
        if (!std::strcmp(argv[k], "--quick")) quick = true;
        else if (!std::strcmp(argv[k], "--max") && k + 1 < argc) max_triangles = std::strtoull(argv[++k], nullptr, 10);
        else if (!std::strcmp(argv[k], "--min") && k + 1 < argc) min_triangles = std::strtoull(argv[++k], nullptr, 10);
        else if (!std::strcmp(argv[k], "--dense-max") && k + 1 < argc) dense_max = std::strtoull(argv[++k], nullptr, 10);
        else if (!std::strcmp(argv[k], "--bunny") && k + 1 < argc) bunny_path = argv[++k];
        else if (!std::strcmp(argv[k], "--json") && k + 1 < argc) json_path = argv[++k];
        else if (!std::strcmp(argv[k], "--epsilon") && k + 1 < argc) g_epsilon = std::atof(argv[++k]);
        else if (!std::strcmp(argv[k], "--dense-samples") && k + 1 < argc) g_dense_samples = std::atoi(argv[++k]);
        else {
            std::fprintf(stderr, "usage: bench_hierarchical [--quick] [--min TRIANGLES] [--max TRIANGLES] [--dense-max PATCHES] [--bunny FILE] [--epsilon E] [--dense-samples N] [--json FILE]\n");
            return 2;
        }
    }
    if (quick) max_triangles = std::min<std::size_t>(max_triangles, 30'000), dense_max = std::min<std::size_t>(dense_max, 4000);
    nlohmann::json out;
    out["epsilon"] = g_epsilon;
    out["note"] = "hierarchical radiosity with the CLI's defaults (epsilon 1e-2 unless --epsilon, min area 1e-4 of the radiating area), the faces as "
                  "input patches, all cores; seconds = meshing + ray scene + solve; peak = resident peak, reset before each case; "
                  "dense = hybrid form factors + direct LU on the same mesh, rel RMS = the hierarchy's per-patch B against it (unsplit: its "
                  "elements held to the input patches)";

    std::printf("1. Furnished room: objects on a grid, every surface triangles\n");
    print_header();
    std::vector<Case> room;
    // A case that outgrows the memory budget (the solver stops with a message) ends its family.
    auto attempt = [&](const std::string &family, const Scene &scene, std::vector<Case> &cases, nlohmann::json &failed) {
        try {
            cases.push_back(run_case(family, scene, dense_max));
            print_case(cases.back());
            return true;
        } catch (const std::exception &e) {
            std::printf("%-6s %s: %s\n", family.c_str(), scene.name.c_str(), e.what());
            failed = {{"scene", scene.name}, {"error", e.what()}};
            return false;
        }
    };
    nlohmann::json failed;
    for (const std::size_t n : {1'000, 3'000, 10'000, 16'000, 30'000, 100'000, 300'000, 1'000'000}) {
        if (n < min_triangles) continue;
        if (n > max_triangles || !attempt("room", room_scene(n), room, failed)) break;
    }
    out["room"] = summarise("room", room);
    if (!failed.is_null()) out["room"]["failed"] = failed;

    if (!bunny_path.empty()) {
        const std::vector<Polygon> bunny = read_bunny(bunny_path);
        std::printf("\n2. Stanford bunny (%zu triangles of the scan) in the room, split 1 -> 4 per level\n", bunny.size());
        print_header();
        std::vector<Case> cases;
        failed = nullptr;
        for (int splits = 0; splits <= 4; ++splits) {
            const Scene scene = bunny_scene(bunny, splits);
            std::size_t n = 0;
            for (const Surface &s : scene.surfaces) n += s.faces.size();
            if (n < min_triangles) continue;
            if (n > max_triangles + max_triangles / 3 || !attempt("bunny", scene, cases, failed)) break;
        }
        out["bunny"] = summarise("bunny", cases);
        if (!failed.is_null()) out["bunny"]["failed"] = failed;
    }
    std::ofstream(json_path) << out.dump(2) << "\n";
    std::printf("wrote %s\n", json_path.c_str());
    return 0;
}
