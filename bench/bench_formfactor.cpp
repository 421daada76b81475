// Form-factor benchmarks (issue: form factors). Prints tables and writes JSON.
//  1. Cornell box at about 1k, 4k and 16k patches: wall time of each estimator (all threads).
//     At 16k, hybrid and pairs are timed on a random sample of rows and scaled to all rows
//     (marked "extrapolated"): the full n² runs take tens of minutes.
//  2. The rays estimator's rays per second over raw Embree rtcIntersect1 throughput on the
//     same number of random rays between surface points, measured in the same run.
//  3. Accuracy per second: error against the closed form versus time, parallel and
//     perpendicular unit squares.
//  4. Obstructed enclosures (a closed room with a grid of floating cubes, and an office with
//     furniture standing on its floor): time of hybrid, adaptive and hemisphere, each one's
//     largest difference from a reference (adaptive at tolerance 1e-5, every entry of about 11
//     rows, and by reciprocity the same columns: every row is checked there), how many checked
//     entries are off by more than 1e-4 (and, for adaptive and hemisphere, by more than their
//     error estimates), and the closure error max |Σ_j F_ij − 1| (exact: 1 in every row of the
//     cube grids; a measure of accuracy for hybrid and adaptive, not for hemisphere, whose
//     points each sum to 1; in the office the floor patches under the furniture see only their
//     uncovered part, so 1 there is no error). At 2401 surfaces adaptive is timed on every 16th
//     row and scaled (marked); the office has no adaptive run. Then the surface matrix, as
//     `lambert formfactor --surfaces` computes it: where the scene has an enclosure (the room,
//     in all three) its rows are not computed (compute_surfaces); timed at 1e-4 and checked like
//     the patch matrix, on the sampled rows whose patch is a surface of its own (every cube face)
//     and by reciprocity their columns, the room's entries included (the same figures for the
//     surface matrix summed from the whole patch matrix beside it), and against that matrix:
//     the entries that differ by more than both estimates.
// Usage: bench_formfactor [--quick] [--only SECTION] [--scene cube_grid|office] [--json FILE]
#include "bench/ray_throughput.h"
#include "core/output_file.h"
#include "formfactor/analytic.h"
#include "formfactor/estimators.h"

#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <tuple>

using namespace lambert;
using formfactor::Method;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

formfactor::Options options(Method m, int samples = 0, double tolerance = 1e-5) {
    formfactor::Options o;
    o.method = m;
    o.samples = samples;
    o.tolerance = tolerance;
    o.seed = 1;
    o.progress = false;
    return o;
}

/// Times rows [0, n) sampled every `stride` rows, scaled to all rows.
double timed_rows(const PatchMesh &mesh, const Visibility &vis, const formfactor::Options &o, std::size_t stride) {
    const formfactor::PatchGeometry geometry(mesh);
    const std::size_t n = mesh.radiating_patches;
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::uint32_t> rows;
    for (std::size_t i = 0; i < n; i += stride) rows.push_back(static_cast<std::uint32_t>(i));
    tbb::parallel_for(std::size_t{0}, rows.size(), [&](std::size_t k) { formfactor::compute_row(mesh, geometry, rows[k], vis, o); });
    return seconds_since(start) * double(n) / double(rows.size());
}

// A 10 × 3 × 10 office: two desks (thin slabs), two cabinets standing on the floor and a
// partition, as in the tests (3328 patches at max_edge 0.35).
const char *const kOffice = R"({"name": "office", "materials": {"m": {"rho": 0.5, "E": 1}}, "surfaces": [
  {"name": "room", "material": "m", "type": "box", "min": [0, 0, 0], "max": [10, 3, 10], "normals": "inward"},
  {"name": "desk1", "material": "m", "type": "box", "min": [1, 0.7, 1], "max": [3, 0.75, 2]},
  {"name": "desk2", "material": "m", "type": "box", "min": [6, 0.7, 1], "max": [8, 0.75, 2]},
  {"name": "cab1", "material": "m", "type": "box", "min": [1, 0, 7], "max": [2, 2, 9]},
  {"name": "cab2", "material": "m", "type": "box", "min": [8, 0, 6], "max": [9.5, 1.5, 8]},
  {"name": "partition", "material": "m", "type": "box", "min": [4.5, 0, 3], "max": [4.6, 1.8, 7]}]})";

std::string scene_with_cubes(int per_side) {
    // A closed 10 × 3 × 10 room (inward box) with per_side² cubes of side 0.3 floating in it,
    // every cube face a surface of its own.
    std::ostringstream s;
    s << R"({"name": "cube_grid", "surfaces": [)"
      << R"({"name": "room", "material": {"rho": 0.5, "E": 1}, "type": "box", "min": [0,0,0], "max": [10,3,10], "normals": "inward"})";
    const char *faces[6] = {"-x", "+x", "-y", "+y", "-z", "+z"};
    for (int a = 0; a < per_side; ++a)
        for (int b = 0; b < per_side; ++b) {
            const double x = 10.0 * (a + 0.5) / per_side - 0.15, z = 10.0 * (b + 0.5) / per_side - 0.15;
            const double y = 1.0 + 0.8 * ((a * 7 + b * 3) % 5) / 5.0;
            for (int f = 0; f < 6; ++f) {
                s << R"(, {"name": "c)" << a << "_" << b << faces[f] << R"(", "material": {"rho": 0.5}, "type": "box", "min": [)" << x
                  << "," << y << "," << z << "], \"max\": [" << x + 0.3 << "," << y + 0.3 << "," << z + 0.3 << "], \"omit\": [";
                bool first = true;
                for (int g = 0; g < 6; ++g)
                    if (g != f) s << (first ? "" : ",") << "\"" << faces[g] << "\"", first = false;
                s << "]}";
            }
        }
    s << "]}";
    return s.str();
}
}  // namespace

int main(int argc, char **argv) {
    bool quick = false;
    int only = 0;  // 0: every section
    std::string json_path = "bench_formfactor.json";
    std::string only_scene;  // section 4: one scene (empty: all)
    for (int k = 1; k < argc; ++k) {
        if (!std::strcmp(argv[k], "--quick")) quick = true;
        else if (!std::strcmp(argv[k], "--only") && k + 1 < argc) only = std::atoi(argv[++k]);
        else if (!std::strcmp(argv[k], "--json") && k + 1 < argc) json_path = argv[++k];
        else if (!std::strcmp(argv[k], "--scene") && k + 1 < argc) only_scene = argv[++k];
        else {
            std::fprintf(stderr, "usage: bench_formfactor [--quick] [--only SECTION] [--scene cube_grid|office] [--json FILE]\n");
            return 2;
        }
    }
    nlohmann::json out;
    const Scene cornell = load_scene("cornell");

    auto section = [&](int k) { return only == 0 || only == k; };
    if (section(1)) {
        std::printf("1. Cornell box: wall time per estimator (default samples: hybrid 16 rays/Gauss point, pairs 256, rays 4096)\n");
        std::printf("%8s %-8s %12s %14s\n", "patches", "method", "seconds", "");
        for (int target : quick ? std::vector<int>{1000} : std::vector<int>{1000, 4000, 16000}) {
            const PatchMesh mesh = mesh_scene(cornell, {.target_patches = target});
            const auto quads = mesh.index_quads();
            const RayScene scene(mesh.vertices, quads);
            for (Method m : {Method::hybrid, Method::pairs, Method::rays}) {
                const bool sample_rows = target > 4000 && m != Method::rays;
                double seconds;
                if (sample_rows) {
                    seconds = timed_rows(mesh, scene, options(m), 64);
                } else {
                    const auto start = std::chrono::steady_clock::now();
                    formfactor::Options o = options(m);
                    o.storage = formfactor::Storage::sparse;
                    formfactor::compute(mesh, scene, o);
                    seconds = seconds_since(start);
                }
                std::printf("%8zu %-8s %12.2f %14s\n", mesh.patches.size(), formfactor::method_name(m), seconds,
                            sample_rows ? "extrapolated" : "");
                std::fflush(stdout);
                out["cornell"].push_back({{"patches", mesh.patches.size()}, {"method", formfactor::method_name(m)},
                                          {"seconds", seconds}, {"extrapolated_from_rows", sample_rows}});
            }
    }

    }
    if (section(2)) {
        std::printf("\n2. rays estimator against raw Embree rtcIntersect1 on as many random rays (same run)\n");
        {
            const PatchMesh mesh = mesh_scene(cornell, {.target_patches = quick ? 1000 : 4000});
            const auto quads = mesh.index_quads();
            const RayScene scene(mesh.vertices, quads);
            const int samples = 1024;
            const auto start = std::chrono::steady_clock::now();
            formfactor::Options o = options(Method::rays, samples);
            o.storage = formfactor::Storage::sparse;
            formfactor::compute(mesh, scene, o);
            const double seconds = seconds_since(start);
            const double rays = double(mesh.radiating_patches) * samples;
            const auto segments = bench::random_segments(mesh, static_cast<std::size_t>(rays), 7);
            const bench::Throughput raw = bench::intersect_throughput(scene, segments, tbb::this_task_arena::max_concurrency(), 1);
            const double ratio = rays / seconds / raw.rays_per_second;
            // The estimator's own rays (cosine-weighted, across the box) cost Embree more than random
            // segments do; timing rtcIntersect1 on exactly those rays separates that from overhead.
            const formfactor::PatchGeometry geometry(mesh);
            std::vector<Ray> own;
            for (std::uint32_t i = 0; i < mesh.radiating_patches; ++i) {
                const auto r = formfactor::shooting_rays(mesh, geometry, i, scene.epsilon(), o);
                own.insert(own.end(), r.begin(), r.end());
            }
            const auto own_start = std::chrono::steady_clock::now();
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, own.size(), 4096), [&](const auto &range) {
                for (std::size_t k = range.begin(); k < range.end(); ++k) (void)scene.intersect(own[k].origin, own[k].direction);
            });
            const double own_rate = double(own.size()) / seconds_since(own_start);
            std::printf("  %zu patches × %d rays: estimator %.2f M rays/s; raw Embree on random segments %.2f M rays/s: ratio %.3f\n",
                        mesh.patches.size(), samples, rays / seconds * 1e-6, raw.rays_per_second * 1e-6, ratio);
            std::printf("  raw Embree on the estimator's own rays %.2f M rays/s: ratio %.3f (the estimator's overhead)\n",
                        own_rate * 1e-6, rays / seconds / own_rate);
            out["rays_vs_embree"] = {{"patches", mesh.patches.size()}, {"rays", rays}, {"estimator_rays_per_second", rays / seconds},
                                     {"embree_random_rays_per_second", raw.rays_per_second}, {"ratio", ratio},
                                     {"embree_same_rays_per_second", own_rate}, {"ratio_same_rays", rays / seconds / own_rate}};
    }

    }
    if (section(3)) {
        std::printf("\n3. Accuracy per second (surfaces meshed at h = 0.25; error against Howell's closed form)\n");
        std::printf("%-22s %-8s %8s %10s %12s\n", "scene", "method", "samples", "seconds", "rel. error");
        for (const char *name : {"parallel_squares", "perpendicular_squares"}) {
            const double exact = std::string(name) == "parallel_squares" ? analytic::parallel_rectangles(1, 1, 1)
                                                                          : analytic::perpendicular_rectangles(1, 1, 1);
            const PatchMesh mesh = mesh_scene(load_scene(name), {.max_edge = 0.25});
            const auto quads = mesh.index_quads();
            const RayScene scene(mesh.vertices, quads);
            for (Method m : {Method::hybrid, Method::pairs, Method::rays, Method::adaptive})
                for (int samples : m == Method::hybrid     ? std::vector<int>{1, 4, 16}
                                   : m == Method::adaptive ? std::vector<int>{3, 5, 7}  // tolerance 1e-3, 1e-5, 1e-7
                                                           : std::vector<int>{64, 1024, 16384, 262144}) {
                    if (quick && samples > 16384) continue;
                    const auto start = std::chrono::steady_clock::now();
                    const formfactor::FormFactors F =
                        formfactor::compute(mesh, scene, m == Method::adaptive ? options(m, 0, std::pow(10.0, -samples)) : options(m, samples));
                    const double seconds = seconds_since(start);
                    const formfactor::SurfaceMatrix S = formfactor::aggregate_surfaces(F, mesh);
                    const double error = std::abs(S.F(0, 1) - exact) / exact;
                    const std::string setting = m == Method::adaptive ? "tol 1e-" + std::to_string(samples) : std::to_string(samples);
                    std::printf("%-22s %-8s %8s %10.4f %12.3g\n", name, formfactor::method_name(m), setting.c_str(), seconds, error);
                    out["accuracy"].push_back({{"scene", name}, {"method", formfactor::method_name(m)}, {"setting", setting},
                                               {"seconds", seconds}, {"relative_error", error}});
                }
    }

    }
    if (section(4)) {
        std::printf("\n4. Obstructed enclosures: a closed room with a grid of floating cubes (one surface per face), and an office\n");
        struct Case {
            std::string name, json;
            double max_edge;
            int per_side;  // cube grids; 0 for the office
        };
        std::vector<Case> cases;
        for (int per_side : quick ? std::vector<int>{8} : std::vector<int>{8, 20})
            cases.push_back({"cube_grid", scene_with_cubes(per_side), 1.0, per_side});
        if (!quick) cases.push_back({"office", kOffice, 0.35, 0});
        for (const Case &c : cases) {
            if (!only_scene.empty() && c.name != only_scene) continue;
            const int per_side = c.per_side;
            const Scene scene = parse_scene_json(c.json, c.name, ".");
            const PatchMesh mesh = mesh_scene(scene, {.max_edge = c.max_edge});
            const auto quads = mesh.index_quads();
            const RayScene rays(mesh.vertices, quads);
            const formfactor::PatchGeometry geometry(mesh);
            // The reference: `adaptive` at tolerance 1e-5 on about 11 rows (every entry of each).
            const std::size_t n = mesh.radiating_patches, stride = std::max<std::size_t>(1, n / 11);
            const auto reference_start = std::chrono::steady_clock::now();
            std::vector<std::uint32_t> sampled;
            for (std::size_t i = 0; i < n; i += stride) sampled.push_back(static_cast<std::uint32_t>(i));
            std::vector<std::vector<double>> reference(sampled.size(), std::vector<double>(n, 0.0));
            {
                formfactor::Options ref = options(Method::adaptive, 0, 1e-5);
                tbb::parallel_for(std::size_t{0}, sampled.size() * n, [&](std::size_t k) {
                    const std::uint32_t i = sampled[k / n], j = static_cast<std::uint32_t>(k % n);
                    if (i != j) reference[k / n][j] = formfactor::adaptive_pair(mesh, geometry, i, j, ref, nullptr).ij.value;
                });
            }
            std::printf("  %s: %zu surfaces, %zu patches; reference: adaptive at tolerance 1e-5 on %zu rows (%.0f s)\n", c.name.c_str(),
                        scene.surfaces.size(), mesh.patches.size(), sampled.size(), seconds_since(reference_start));
            // Each reference row i also gives column i by reciprocity, F_ji = A_i F_ij / A_j: every
            // row of the matrix is checked at the sampled columns.
            struct Difference {
                double rows = 0, columns = 0;
                std::size_t over = 0;     // entries off by more than `limit`
                std::size_t outside = 0;  // entries off by more than their error estimate, the reference's tolerance and 1e-9
            };
            auto worst_difference = [&](const formfactor::FormFactors &F, double limit) {
                Difference d;
                for (std::size_t r = 0; r < sampled.size(); ++r) {
                    const std::uint32_t i = sampled[r];
                    for (std::size_t j = 0; j < n; ++j) {
                        if (j == i) continue;
                        const double exact_ij = reference[r][j], exact_ji = reference[r][j] * mesh.patches[i].area / mesh.patches[j].area;
                        const double row = std::abs(F.value(i, j) - exact_ij), column = std::abs(F.value(j, i) - exact_ji);
                        d.rows = std::max(d.rows, row), d.columns = std::max(d.columns, column);
                        d.over += (row > limit) + (column > limit);
                        d.outside += (row > F.std_error(i, j) + 1e-5 * exact_ij + 1e-9) + (column > F.std_error(j, i) + 1e-5 * exact_ji + 1e-9);
                    }
                }
                return d;
            };
            // The same at the surface level, on the sampled rows whose patch is a surface of its
            // own (the cube faces): reference F_GH = Σ_{j∈H} F_ij, and F_HG = A_G F_GH / A_H.
            struct SurfaceDifference {
                double worst = 0, largest_estimate = 0;
                std::size_t checked = 0, over = 0, outside = 0;
            };
            auto surface_difference = [&](const formfactor::SurfaceMatrix &S, double limit) {
                SurfaceDifference d;
                const auto m = static_cast<std::size_t>(S.F.rows());
                for (std::size_t r = 0; r < sampled.size(); ++r) {
                    const std::uint32_t i = sampled[r];
                    const auto G = static_cast<Eigen::Index>(mesh.patches[i].surface);
                    if (mesh.surfaces[static_cast<std::size_t>(G)].patch_count != 1) continue;
                    std::vector<double> exact(m, 0.0);
                    for (std::size_t j = 0; j < n; ++j) exact[mesh.patches[j].surface] += reference[r][j];
                    for (std::size_t h = 0; h < m; ++h) {
                        const auto H = static_cast<Eigen::Index>(h);
                        const double exact_HG = exact[h] * S.areas[static_cast<std::size_t>(G)] / S.areas[h];
                        for (const auto &[value, estimate, truth] : {std::tuple{S.F(G, H), S.E(G, H), exact[h]}, std::tuple{S.F(H, G), S.E(H, G), exact_HG}}) {
                            const double off = std::abs(value - truth);
                            d.worst = std::max(d.worst, off);
                            d.largest_estimate = std::max(d.largest_estimate, estimate);
                            d.over += off > limit;
                            d.outside += off > estimate + 1e-5 * truth + 1e-9;
                            ++d.checked;
                        }
                    }
                }
                return d;
            };
            auto print_surface_difference = [&](const SurfaceDifference &d, double limit) {
                std::printf("max |F_GH - reference| %.2e (%zu of %zu over %.0e; %zu outside their error estimates, the largest %.2e)", d.worst, d.over,
                            d.checked, limit, d.outside, d.largest_estimate);
            };
            auto surface_json = [](const SurfaceDifference &d) {
                return nlohmann::json{{"max_error_vs_reference", d.worst}, {"entries_checked", d.checked}, {"entries_over_limit", d.over},
                                      {"entries_outside_estimate", d.outside}, {"largest_error_estimate", d.largest_estimate}};
            };
            formfactor::SurfaceMatrix every_row;  // summed from hemisphere's patch matrix at 1e-4
            struct Run {
                Method method;
                int samples;
                double tolerance;
            };
            std::vector<Run> runs = {{Method::hybrid, 4, 0},        {Method::hybrid, 16, 0},         {Method::adaptive, 0, 1e-2},
                                     {Method::hemisphere, 0, 1e-3}, {Method::hemisphere, 0, 3e-4}, {Method::hemisphere, 0, 1e-4}};
            if (per_side == 8) runs.push_back({Method::adaptive, 0, 1e-3});
            if (per_side == 0) runs.erase(runs.begin() + 2);  // the office: no `adaptive` (tens of minutes)
            for (const Run &run : runs) {
                formfactor::Options o = options(run.method, run.samples, run.tolerance);
                const bool deterministic = run.method == Method::adaptive || run.method == Method::hemisphere;
                const std::string setting = deterministic ? "tolerance " + std::to_string(run.tolerance).substr(0, 6)
                                                                           : std::to_string(run.samples) + " rays/point";
                if (per_side == 20 && run.method == Method::adaptive) {
                    // Most of an hour for the whole matrix: every 16th row, scaled (adaptive's rows
                    // hold j > i only, so strided rows sample the triangle's rows evenly).
                    const double seconds = timed_rows(mesh, rays, o, 16);
                    std::printf("    %-10s %-17s: %7.1f s (extrapolated from every 16th row)\n", formfactor::method_name(run.method),
                                setting.c_str(), seconds);
                    out["obstructed"].push_back({{"scene", c.name}, {"surfaces", scene.surfaces.size()}, {"patches", mesh.patches.size()},
                                                 {"method", formfactor::method_name(run.method)}, {"tolerance", run.tolerance},
                                                 {"seconds", seconds}, {"extrapolated_from_rows", true}});
                    continue;
                }
                const auto start = std::chrono::steady_clock::now();
                const formfactor::FormFactors F = formfactor::compute(mesh, rays, o);
                const double seconds = seconds_since(start);
                const formfactor::Diagnostics d = formfactor::diagnose(F, mesh);
                const double closure = std::max(std::abs(d.row_sum_max - 1), std::abs(d.row_sum_min - 1));
                const double limit = 1e-4;  // the accuracy asked of obstructed enclosures
                const Difference worst = worst_difference(F, limit);
                std::printf("    %-10s %-17s: %7.2f s, max |F - reference| rows %.2e columns %.2e (%zu of %zu over %.0e", formfactor::method_name(run.method),
                            setting.c_str(), seconds, worst.rows, worst.columns, worst.over, 2 * sampled.size() * (n - 1), limit);
                if (deterministic) std::printf("; %zu outside their error estimates", worst.outside);
                std::printf("), closure error max %.2e, reciprocity max %.2e (absolute %.2e)\n", closure, d.reciprocity_max, d.reciprocity_absolute_max);
                SurfaceDifference surfaces;
                if (run.method == Method::hemisphere && run.tolerance == 1e-4) {
                    every_row = formfactor::aggregate_surfaces(F, mesh);
                    if (per_side > 0) {
                        surfaces = surface_difference(every_row, limit);
                        std::printf("      its surface matrix (every row): ");
                        print_surface_difference(surfaces, limit);
                        std::printf("\n");
                    }
                }
                std::fflush(stdout);
                out["obstructed"].push_back({{"scene", c.name}, {"surfaces", scene.surfaces.size()}, {"patches", mesh.patches.size()},
                                             {"method", formfactor::method_name(run.method)}, {"samples", run.samples},
                                             {"tolerance", run.tolerance}, {"seconds", seconds},
                                             {"max_error_vs_reference", std::max(worst.rows, worst.columns)},
                                             {"max_error_rows", worst.rows}, {"max_error_columns", worst.columns},
                                             {"entries_checked", 2 * sampled.size() * (n - 1)}, {"error_limit", limit},
                                             {"entries_over_limit", worst.over}, {"reference_rows", sampled.size()},
                                             {"entries_outside_estimate", deterministic ? nlohmann::json(worst.outside) : nlohmann::json()},
                                             {"closure_error_max", closure},
                                             {"reciprocity_max", d.reciprocity_max},
                                             {"reciprocity_absolute_max", d.reciprocity_absolute_max}});
                if (surfaces.checked) out["obstructed"].back()["surface_matrix"] = surface_json(surfaces);
            }
            // The surface matrix with the room's rows left out, checked against the reference (on
            // the cube grids, whose cube faces are surfaces of their own) and against the surface
            // matrix summed from every row: how many entries differ by more than both estimates.
            const formfactor::Options o = options(Method::hemisphere, 0, 1e-4);
            const auto start = std::chrono::steady_clock::now();
            const formfactor::SurfaceRun run = formfactor::compute_surfaces(mesh, rays, o);
            const double seconds = seconds_since(start);
            if (run.enclosure < 0) throw std::runtime_error(c.name + ": the room is no enclosure");
            std::printf("    %-10s %-17s: %7.2f s for the %zu-surface matrix, the room's %u rows left out (its rows sum to %.6f): ", "hemisphere",
                        "tolerance 0.0001", seconds, run.S.names.size(), mesh.surfaces[static_cast<std::size_t>(run.enclosure)].patch_count,
                        run.enclosure_row_sum);
            nlohmann::json j = {{"scene", c.name}, {"surfaces", scene.surfaces.size()}, {"patches", mesh.patches.size()},
                                {"method", "hemisphere"}, {"tolerance", 1e-4}, {"seconds", seconds}, {"output", "surface matrix"},
                                {"rows_left_out", mesh.surfaces[static_cast<std::size_t>(run.enclosure)].patch_count},
                                {"enclosure_row_sum", run.enclosure_row_sum}};
            if (per_side > 0) {
                const SurfaceDifference difference = surface_difference(run.S, 1e-4);
                print_surface_difference(difference, 1e-4);
                j.update(surface_json(difference));
            }
            double apart = 0;
            std::size_t beyond = 0;
            for (Eigen::Index g = 0; g < run.S.F.rows(); ++g)
                for (Eigen::Index h = 0; h < run.S.F.cols(); ++h) {
                    const double d = std::abs(run.S.F(g, h) - every_row.F(g, h));
                    apart = std::max(apart, d);
                    beyond += d > run.S.E(g, h) + every_row.E(g, h);
                }
            std::printf("%sagainst every row: max difference %.2e, %zu of %zu beyond both estimates, the largest estimate %.2e (every row %.2e)\n",
                        per_side > 0 ? "; " : "", apart, beyond, static_cast<std::size_t>(run.S.F.size()), run.S.E.maxCoeff(), every_row.E.maxCoeff());
            std::fflush(stdout);
            j.update({{"max_difference_from_every_row", apart}, {"entries_beyond_both_estimates", beyond},
                      {"largest_error_estimate_every_row", every_row.E.maxCoeff()}});
            if (per_side == 0) j["largest_error_estimate"] = run.S.E.maxCoeff();
            out["obstructed"].push_back(j);
        }
    }
    write_text_file(json_path, out.dump(2) + "\n");
    std::printf("\nwrote %s\n", json_path.c_str());
    return 0;
}
