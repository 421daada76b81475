// `lambert radiosity SCENE [--max-edge H | --patches N] [--solver S] [--tol T] [--ff F.mtx]
//   [form-factor flags] -o OUTDIR`: solves (I − ρF) B = E and writes OUTDIR/patches.csv,
//   OUTDIR/solution.json, OUTDIR/baked.ply and, with a camera, OUTDIR/image.exr and image.png.
#include "cli/commands.h"
#include "cli/distributed.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/memory.h"
#include "core/image.h"
#include "core/interrupt.h"
#include "core/output_file.h"
#include "core/ray_scene.h"
#include "formfactor/formfactor.h"
#include "radiosity/hierarchical.h"
#include "radiosity/radiosity.h"
#include "radiosity/render.h"
#include "radiosity/stochastic.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

namespace lambert::cli {

namespace {
struct RadiosityOptions {
    std::string scene;
    MeshFlags mesh;
    FormFactorFlags ff;
    SolverFlags solver;
    int max_shots = 0;
    double unshot_fraction = 0;
    std::string ff_file;
    double ff_row_tolerance = 1e-3;
    int spp = 16;
    std::string filter = "box", shading = "flat";
    double filter_radius = 0, filter_sigma = 0;
    std::string output;
    CommonOptions common;
};

/// F from a Matrix Market file, checked against the scene: size, no negative entry, rows ≤ 1.
formfactor::FormFactors load_ff(const std::string &path, std::size_t n, double row_tolerance) {
    return formfactor::from_matrix(formfactor::read_matrix_market(path, /*form_factors=*/true), n, path, row_tolerance);
}

void write_baked_ply(const std::filesystem::path &path, const PatchMesh &mesh, const radiosity::Radiosity &B) {
    // Vertex colours: radiance L = B/π averaged (area-weighted) over the adjacent patches of the
    // same surface and plane (corner_radiosity), so colours never bleed across creases or between surfaces; tone-mapped
    // with an exposure that puts the 95th percentile of non-emitting patches at 0.8, sRGB-encoded.
    const auto n = static_cast<std::uint32_t>(B.rows());
    std::vector<double> luminance;
    for (std::uint32_t i = 0; i < n; ++i)
        if (!mesh.surfaces[mesh.patches[i].surface].material.is_emitter()) luminance.push_back(B.row(i).maxCoeff() * kInvPi);
    double exposure = 1;
    if (!luminance.empty()) {
        std::nth_element(luminance.begin(), luminance.begin() + luminance.size() * 95 / 100, luminance.end());
        const double l95 = luminance[luminance.size() * 95 / 100];
        if (l95 > 0) exposure = 0.8 / l95;
    }
    // One baked vertex per (surface, vertex, corner radiosity): a crease of the surface, where
    // the corners differ, gets a vertex per side.
    const auto corners = radiosity::corner_radiosity(mesh, B);
    std::map<std::tuple<std::uint32_t, std::uint32_t, double, double, double>, std::uint32_t> vertex_of;
    std::vector<Point3> points;
    std::vector<Eigen::RowVector3d> colour;
    std::vector<std::array<std::uint32_t, 4>> faces(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        const Patch &p = mesh.patches[i];
        for (int k = 0; k < p.vertex_count(); ++k) {
            const Eigen::RowVector3d &c = corners[i][k];
            const auto [it, inserted] = vertex_of.emplace(std::make_tuple(p.surface, p.v[k], c(0), c(1), c(2)), static_cast<std::uint32_t>(points.size()));
            if (inserted) points.push_back(mesh.vertices[p.v[k]]), colour.push_back(corners[i][k] * kInvPi);
            faces[i][k] = it->second;
        }
    }
    OutputFile out(path);
    {
        std::ofstream os(out.temp_path(), std::ios::binary);
        os << "ply\nformat binary_little_endian 1.0\ncomment Lambert radiosity: vertex colours are tone-mapped radiance B/pi (exposure "
           << exposure << "), face B_r B_g B_b in W/m^2\n";
        os << "element vertex " << points.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
           << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
        os << "element face " << n << "\nproperty list uchar int vertex_indices\nproperty float B_r\nproperty float B_g\nproperty float B_b\nend_header\n";
        auto put = [&os](const auto &value) { os.write(reinterpret_cast<const char *>(&value), sizeof value); };
        for (std::size_t v = 0; v < points.size(); ++v) {
            for (int c = 0; c < 3; ++c) put(static_cast<float>(points[v][c]));
            for (int c = 0; c < 3; ++c) put(static_cast<unsigned char>(std::lround(255 * linear_to_srgb(exposure * colour[v](c)))));
        }
        for (std::uint32_t i = 0; i < n; ++i) {
            const auto count = static_cast<unsigned char>(mesh.patches[i].vertex_count());
            put(count);
            for (int k = 0; k < count; ++k) put(static_cast<std::int32_t>(faces[i][k]));
            for (int c = 0; c < 3; ++c) put(static_cast<float>(B(i, c)));
        }
        os.flush();
        if (!os) throw InputError(path.string(), "cannot write");
    }
    out.commit();
}

/// image.exr and image.png of B on `mesh` through the scene's camera; the solution.json entry.
nlohmann::json write_images(const RadiosityOptions &o, const Scene &scene, const PatchMesh &mesh, const radiosity::Radiosity &B,
                            const std::filesystem::path &dir) {
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    radiosity::RenderOptions render;
    render.spp = o.spp;
    render.filter = make_filter(o.filter, o.filter_radius, o.filter_sigma);
    render.smooth = o.shading == "smooth";
    render.seed = o.ff.seed;
    render.threads = o.ff.threads;
    render.progress = !o.common.quiet;
    render.max_memory = static_cast<std::size_t>(o.ff.max_memory_gb * 1e9);
    const Image image = radiosity::render_solution(mesh, rays, *scene.camera, B, render).image;
    write_image(dir / "image.exr", image);
    write_image(dir / "image.png", image);
    return {{"spp", o.spp}, {"filter", o.filter}, {"shading", o.shading}, {"width", image.width}, {"height", image.height}};
}

nlohmann::json rgb_json(const RGB &v) { return nlohmann::json::array({v.x, v.y, v.z}); }

void print_balance(const radiosity::EnergyBalance &b) {
    std::fprintf(stderr, "  power (W, r g b): emitted %.6g %.6g %.6g, absorbed %.6g %.6g %.6g, escaped %.6g %.6g %.6g\n", b.emitted.x,
                 b.emitted.y, b.emitted.z, b.absorbed.x, b.absorbed.y, b.absorbed.z, b.escaped.x, b.escaped.y, b.escaped.z);
}

/// solution.json's energy_balance_watts; `how` ends its note (how the terms were found).
nlohmann::json balance_json(const radiosity::EnergyBalance &b, const Scene &scene, const std::string &how) {
    return {{"emitted", rgb_json(b.emitted)}, {"absorbed", rgb_json(b.absorbed)}, {"escaped", rgb_json(b.escaped)},
            {"note", "areas in m² (scene length unit " + scene.length_unit + "); " + how}};
}

/// baked.ply of B on `mesh` and, with a camera, image.exr and image.png (their entry goes into
/// j["image"]); returns the images' part of the "wrote" line.
std::string write_pictures(const RadiosityOptions &o, const Scene &scene, const PatchMesh &mesh, const radiosity::Radiosity &B,
                           const std::filesystem::path &dir, nlohmann::json &j) {
    write_baked_ply(dir / "baked.ply", mesh, B);
    if (scene.camera) {
        j["image"] = write_images(o, scene, mesh, B, dir);
        return ", image.exr, image.png";
    }
    if (!o.common.quiet) std::fprintf(stderr, "%s: note: the scene has no camera, so no image is rendered\n", scene.source.c_str());
    return "";
}

/// elements.csv: the leaves of the hierarchical solution, with their input patch.
std::string elements_csv(const radiosity::HierarchicalSolution &s) {
    std::ostringstream csv;
    csv.precision(12);
    csv << "id,patch,surface,area,cx,cy,cz,B_r,B_g,B_b\n";
    for (std::uint32_t k = 0; k < s.elements.radiating_patches; ++k) {
        const Patch &p = s.elements.patches[k];
        csv << k << "," << s.element_patch[k] << "," << csv_field(s.elements.surfaces[p.surface].name) << "," << p.area << ","
            << p.centroid.x << "," << p.centroid.y << "," << p.centroid.z;
        for (int c = 0; c < 3; ++c) csv << "," << s.B(k, c);
        csv << "\n";
    }
    return csv.str();
}

/// A number as %g prints it (std::to_string would print 1e-9 as 0.000000).
std::string number(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", x);
    return text;
}

/// One rule for a solve that stops short of its target (--tol, --target-error): an error, exit
/// 1, and nothing written (the output directory removed where this run made it and it is
/// empty); with --keep-partial the result is written first, marked "converged": false.
/// `shortfall` says what was not reached (empty: converged).
void refuse_unless_kept(const RadiosityOptions &o, const std::string &shortfall, const std::filesystem::path &dir, bool made_dir) {
    if (shortfall.empty() || o.ff.keep_partial) return;
    std::error_code ec;
    if (made_dir && std::filesystem::is_empty(dir, ec)) std::filesystem::remove(dir, ec);
    throw ResourceError(shortfall + "; nothing written (--keep-partial writes the result, marked \"converged\": false)");
}

/// After the outputs: a kept result that did not converge still exits 1.
void fail_if_short(const std::string &shortfall) {
    if (!shortfall.empty()) throw ResourceError(shortfall + "; wrote the result marked \"converged\": false (--keep-partial)");
}

/// Before any work: where ρ is so close to 1 that the solver would stop short, say so and which
/// solver does not (a warning: printed with --quiet too).
void warn_if_slow(const Scene &scene, const PatchMesh &mesh, const RadiosityOptions &o) {
    const std::string w = radiosity::slow_solver_warning(o.solver.solver, radiosity::max_reflectance(mesh), o.solver.tol, o.solver.max_iterations,
                                                         mesh.radiating_patches);
    if (!w.empty()) std::fprintf(stderr, "%s: warning: %s\n", scene.source.c_str(), w.c_str());
}

/// --solver hierarchical: no matrix; the leaves' solution, and its area averages per input patch.
void run_hierarchical(const RadiosityOptions &o, const Scene &scene, const PatchMesh &mesh, const std::filesystem::path &dir, bool made_dir,
                      std::chrono::steady_clock::time_point start) {
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    // Under mpirun every rank refines and sweeps its own run of the patches and they share the
    // splits and B: every rank holds one process's solution, bit for bit; rank 0 writes it.
    radiosity::HierarchicalOptions options = o.solver.hierarchical(o.ff, !o.common.quiet);
    const MpiGroup group;
    if (Ranks::distributed()) options.sharing = &group;
    const radiosity::HierarchicalSolution s = radiosity::solve_hierarchical(mesh, rays, options);
    if (Ranks::rank() != 0) return;
    const double m2 = scene.meters_per_unit * scene.meters_per_unit;
    const radiosity::EnergyBalance balance = radiosity::energy_balance(s, m2);
    const std::string shortfall =
        s.record.converged ? "" : "solver hierarchical did not reach --tol " + number(o.solver.tol) + " in its iteration limit (raise --max-iterations)";
    refuse_unless_kept(o, shortfall, dir, made_dir);

    write_text_file(dir / "patches.csv", patch_table_csv(mesh, [&](std::size_t i) {
                        const auto row = static_cast<Eigen::Index>(i);
                        return RGB(s.patch_B(row, 0), s.patch_B(row, 1), s.patch_B(row, 2));
                    }));
    write_text_file(dir / "elements.csv", elements_csv(s));
    const radiosity::HierarchicalStats &st = s.stats;
    nlohmann::json j;
    j["scene"] = scene.source;
    j["patches"] = mesh.radiating_patches;
    j["elements"] = s.elements.radiating_patches;
    j["solver"] = "hierarchical";
    j["tol"] = o.solver.tol;
    j["converged"] = s.record.converged;
    j["iterations"] = s.record.iterations;
    j["residual_history"] = s.record.residuals;
    j["hierarchical"] = radiosity::describe(s);
    j["energy_balance_watts"] = balance_json(balance, scene, "in a closed scene emitted = absorbed");
    const std::string images = write_pictures(o, scene, s.elements, s.B, dir, j);
    write_text_file(dir / "solution.json", j.dump(2) + "\n");
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // Timings and memory go to their own file: everything else is the same bytes for any thread
    // count and any number of ranks. They are rank 0's: its memory, and under mpirun its time in
    // the exchanges.
    nlohmann::json timings{{"seconds", {{"solve", s.record.seconds}, {"total", total}}},
                           {"memory_bytes", {{"peak_resident", st.peak_bytes}, {"hierarchy", st.hierarchy_bytes}}}};
    if (st.processes > 1)
        timings["ranks"] = {{"ranks", st.processes}, {"exchange_seconds", st.exchange_seconds}, {"exchange_bytes_received", st.exchange_bytes}};
    write_text_file(dir / "timings.json", timings.dump(2) + "\n");
    if (!o.common.quiet) {
        std::fprintf(stderr, "%s: %u patches, %zu leaf elements, solver hierarchical (epsilon %g): %s after %d sweeps, change %.3g, %.2f s, peak %s\n",
                     scene.source.c_str(), mesh.radiating_patches, st.leaves, s.epsilon, s.record.converged ? "converged" : "NOT converged",
                     s.record.iterations, s.record.residuals.empty() ? 0.0 : s.record.residuals.back(), s.record.seconds,
                     format_bytes(double(st.peak_bytes)).c_str());
        std::fprintf(stderr, "  %zu links (%zu element-element, %zu with a cluster end), %zu partly visible; the oracle's bounds summed per leaf %.3g of the mean B (a worst case: every link off by its bound, one sign)\n",
                     st.links, st.element_links, st.links - st.element_links, st.partial, st.error_estimate);
        if (st.processes > 1)
            std::fprintf(stderr, "  on %u ranks, each refining and sweeping its run of the patches: rank 0 held %s of the hierarchy and spent %.3f s in the exchanges (%.3g MB received)\n",
                         st.processes, format_bytes(double(st.hierarchy_bytes)).c_str(), st.exchange_seconds, 1e-6 * st.exchange_bytes);
        print_balance(balance);
        std::fprintf(stderr, "  wrote %s/{patches.csv, elements.csv, solution.json, timings.json, baked.ply%s}\n", o.output.c_str(), images.c_str());
    }
    fail_if_short(shortfall);
}

/// --solver stochastic-jacobi | random-walk: no matrix; B per patch with its standard error.
void run_stochastic(const RadiosityOptions &o, const Scene &scene, const PatchMesh &mesh, const std::filesystem::path &dir, bool made_dir,
                    std::chrono::steady_clock::time_point start) {
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    // Under mpirun every rank shoots its blocks of each pass's rays and the tallies are summed:
    // every rank holds the solution, the same bits as one process's; rank 0 writes it.
    radiosity::StochasticOptions options = o.solver.stochastic(o.ff, !o.common.quiet);
    const MpiGroup sharing;
    if (Ranks::distributed()) options.sharing = &sharing;
    const radiosity::StochasticSolution s = radiosity::solve_stochastic(mesh, rays, options);
    if (Ranks::rank() != 0) return;
    const double m2 = scene.meters_per_unit * scene.meters_per_unit;
    const radiosity::EnergyBalance balance = radiosity::energy_balance(s, mesh, m2);
    auto rgb = [](const radiosity::Radiosity &M) {
        return [&M](std::size_t i) {
            const auto row = static_cast<Eigen::Index>(i);
            return RGB(M(row, 0), M(row, 1), M(row, 2));
        };
    };
    const std::string shortfall =
        s.record.converged ? ""
        : o.solver.target_error > 0 && s.error_estimate > o.solver.target_error
            ? "solver " + s.method + " did not reach --target-error " + number(o.solver.target_error) + " in " + std::to_string(s.batches) +
                  " batches (estimated " + number(s.error_estimate) + ")"
            : "solver " + s.method + " stopped its iterations short (ρ too close to 1): the result is biased low";
    refuse_unless_kept(o, shortfall, dir, made_dir);
    write_text_file(dir / "patches.csv", patch_table_csv(mesh, rgb(s.B), rgb(s.stderr_B)));
    nlohmann::json j;
    j["scene"] = scene.source;
    j["patches"] = mesh.radiating_patches;
    j["solver"] = s.method;
    j["seed"] = o.ff.seed;
    j["converged"] = s.record.converged;
    j["iterations"] = s.record.iterations;
    j["stochastic"] = radiosity::describe(s);
    j["energy_balance_watts"] = balance_json(balance, scene, "absorbed from the estimated irradiance, escaped = emitted − absorbed");
    const std::string images = write_pictures(o, scene, mesh, s.B, dir, j);
    write_text_file(dir / "solution.json", j.dump(2) + "\n");
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // Timings and memory go to their own file: everything else is the same bytes for any thread count.
    const double rays_per_second = s.record.seconds > 0 ? double(s.rays) / s.record.seconds : 0.0;
    write_text_file(dir / "timings.json", nlohmann::json{{"seconds", {{"solve", s.record.seconds}, {"total", total}}},
                                                         {"rays_per_second", rays_per_second},
                                                         {"memory_bytes", {{"peak_resident", s.peak_bytes}}}}
                                                  .dump(2) +
                                              "\n");
    if (!o.common.quiet) {
        std::fprintf(stderr, "%s: %u patches, solver %s: %d batches, %.4g rays, relative RMS error %.3g (estimated), %.2f s (%.3g M rays/s), peak %s\n",
                     scene.source.c_str(), mesh.radiating_patches, s.method.c_str(), s.batches, double(s.rays), s.error_estimate,
                     s.record.seconds, 1e-6 * rays_per_second, format_bytes(double(s.peak_bytes)).c_str());
        std::fprintf(stderr, "  %.3g%% of the rays met no radiating front face%s\n", 100 * s.lost_share,
                     s.closed && s.method == "stochastic-jacobi" ? " (closed: constant control variate)" : "");
        print_balance(balance);
        if (s.unreached > 0)
            std::fprintf(stderr, "  warning: no ray reached %zu of the patches in any batch: their stderr of 0 is not a certainty (raise --rays; a patch inside a solid is never reached)\n",
                         s.unreached);
        std::fprintf(stderr, "  wrote %s/{patches.csv (with stderr_r,g,b), solution.json, timings.json, baked.ply%s}\n", o.output.c_str(), images.c_str());
    }
    fail_if_short(shortfall);
}

void run(const RadiosityOptions &o) {
    const auto start = std::chrono::steady_clock::now();
    const Scene scene = load_scene(o.scene);
    if (!scene.has_emitter())
        throw InputError(scene.source, "no surface emits light (expected a material with E > 0): radiosity would be zero everywhere");
    const PatchMesh mesh = o.mesh.mesh(scene, o.common.quiet, o.ff.max_memory_gb);
    // --solver auto: the dense path (an n² matrix of form factors, an n³ LU) while it takes
    // seconds, the hierarchy beyond; a matrix given with --ff is solved as it is.
    RadiosityOptions chosen = o;
    const std::size_t n = mesh.radiating_patches;
    if (o.solver.solver == "auto") {
        chosen.solver.solver = !o.ff_file.empty() ? "direct" : o.solver.choose(n);
        if (!o.common.quiet && Ranks::rank() == 0)
            std::fprintf(stderr, "%s: %zu patches: --solver auto chose %s (%s)\n", scene.source.c_str(), n, chosen.solver.solver.c_str(),
                         !o.ff_file.empty() ? "the matrix given with --ff"
                         : n <= radiosity::kAutoDenseLimit
                             ? "up to 3000 patches the dense matrix and its LU take seconds; --solver hierarchical for the hierarchy"
                             : "beyond 3000 patches the dense path grows as n^2 in form factors and n^3 in the LU; --solver direct to force it");
    }
    const std::filesystem::path dir(o.output);
    std::error_code ec;
    const bool made_dir = !std::filesystem::exists(dir, ec);
    // Under mpirun the form factors' rows, the stochastic solvers' rays and the hierarchy's
    // subtrees are shared; a partial result is not gathered.
    if (Ranks::distributed() && o.ff.keep_partial) throw InputError("--keep-partial", kNoKeepPartialUnderMpi);
    if (Ranks::rank() == 0) warn_if_slow(scene, mesh, chosen);
    if (chosen.solver.solver == "hierarchical") {
        if (Ranks::rank() == 0) make_output_directory(dir);
        return run_hierarchical(chosen, scene, mesh, dir, made_dir, start);
    }
    if (radiosity::is_stochastic(chosen.solver.solver)) {
        if (!o.ff_file.empty()) throw InputError("--ff", "solver " + chosen.solver.solver + " shoots rays and uses no form-factor matrix");
        if (Ranks::rank() == 0) make_output_directory(dir);
        return run_stochastic(chosen, scene, mesh, dir, made_dir, start);
    }
    // Under mpirun every rank computes its block of F's rows. A solver that runs on distributed
    // rows (jacobi, block-gauss-seidel) solves on them, the ranks sharing B each sweep, so F is
    // never gathered; for the others rank 0 gathers F and solves. Rank 0 writes: for all but
    // block-gauss-seidel (whose iterates depend on the deal) the same bits as one process's.
    formfactor::Options ff_options = o.ff.options(!o.common.quiet);
    bool solver_shares = false;
    for (const radiosity::SolverInfo &info : radiosity::solvers()) solver_shares = solver_shares || (info.name == chosen.solver.solver && info.distributed);
    // The corrections, where asked, run on the ranks' rows too.
    const bool on_ranks = Ranks::distributed() && o.ff_file.empty() && solver_shares;
    std::optional<MpiRows> share;
    if (Ranks::distributed() && o.ff_file.empty()) {
        share.emplace(mesh, ff_options.method, on_ranks);
        ff_options.distribution = &*share;
        if (on_ranks) ff_options.storage = share->storage(n, ff_options);
    }
    if (o.ff_file.empty()) {
        // F and its errors, and for direct the LU besides: stop before computing n² entries that
        // cannot be held (on the ranks: this rank's rows, where they are stored dense).
        const std::size_t budget = memory_budget(static_cast<std::size_t>(o.ff.max_memory_gb * 1e9));
        const double rows_here = on_ranks ? double(share->rows_here()) : double(n);
        const double bytes = (chosen.solver.solver == "direct" ? 3.0 : 2.0) * rows_here * double(n) * sizeof(double);
        if (bytes > double(budget) && !(on_ranks && ff_options.storage == formfactor::Storage::sparse))
            throw ResourceError("the dense path for " + std::to_string(n) + " patches (F, its errors" +
                                (chosen.solver.solver == "direct" ? ", the LU" : "") + ") needs " + format_bytes(bytes) +
                                (on_ranks ? " on each rank" : "") + ", more than the " + format_bytes(double(budget)) +
                                " budget; use --solver hierarchical (no matrix), fewer patches, --max-memory" +
                                (Ranks::distributed() ? ", or more ranks with --solver jacobi" : ""));
    }
    if (share && !o.common.quiet && Ranks::rank() == 0)
        std::fprintf(stderr, "%s: %d MPI ranks, rows dealt by estimated cost; rank 0 computes %zu of %zu rows (%.1f%% of the cost); %s\n",
                     scene.source.c_str(), Ranks::size(), share->rows_here(), n, 100 * share->cost_share_here(),
                     on_ranks ? ("solver " + chosen.solver.solver + " on the ranks' rows, sharing B each sweep").c_str() : "rank 0 gathers F and solves");
    if (Ranks::rank() != 0 && !on_ranks) {
        if (share) {
            const auto quads = mesh.index_quads();
            const RayScene rays(mesh.vertices, quads);
            formfactor::compute(mesh, rays, ff_options);
        }
        return;
    }
    if (Ranks::rank() == 0) make_output_directory(dir);

    formfactor::FormFactors F;
    double ff_seconds = 0;
    const auto ff_start = std::chrono::steady_clock::now();
    if (!o.ff_file.empty()) {
        F = load_ff(o.ff_file, mesh.radiating_patches, o.ff_row_tolerance);
    } else {
        const auto quads = mesh.index_quads();
        const RayScene rays(mesh.vertices, quads);
        F = formfactor::compute(mesh, rays, ff_options);
        if (F.partial) {
            // --keep-partial, interrupted in the form factors: what is done is the rows computed.
            hold_interrupt_watchdog();
            std::ostringstream comment;
            comment << "Lambert form factors of " << scene.source << ", " << F.size() << " patches, method " << o.ff.method
                    << "; interrupted, so nothing was solved\n"
                    << partial_rows_comment(F, "radiosity --keep-partial");
            formfactor::write_matrix_market(dir / "F.partial.mtx", F, false, comment.str());
            std::fprintf(stderr, "%s: interrupted in the form factors: wrote the %zu of %zu rows computed to F.partial.mtx (--keep-partial)\n",
                         o.output.c_str(), F.rows_done.size(), F.size());
            throw Interrupted();
        }
        o.ff.correct(F, mesh, on_ranks ? &*share : nullptr);
    }
    ff_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ff_start).count();

    radiosity::System system = radiosity::make_system(mesh, F);
    if (on_ranks) system.exchange = &*share;
    radiosity::Options ro;
    ro.solver = chosen.solver.solver;
    ro.tol = o.solver.tol;
    ro.max_iterations = o.solver.max_iterations;
    ro.max_shots = o.max_shots;
    ro.unshot_fraction = o.unshot_fraction;
    const radiosity::Solution solution = radiosity::solve(system, ro);
    const double m2 = scene.meters_per_unit * scene.meters_per_unit;
    const radiosity::EnergyBalance balance = radiosity::energy_balance(system, solution.B, m2);
    if (Ranks::rank() != 0) return;  // every rank has B; rank 0 writes it
    const std::string shortfall = solution.converged ? ""
                                  : "solver " + solution.solver + " did not reach --tol " + number(o.solver.tol) +
                                        " in its iteration limit (raise --max-iterations)";
    refuse_unless_kept(o, shortfall, dir, made_dir);

    write_text_file(dir / "patches.csv", patch_table_csv(mesh, [&](std::size_t i) {
                        const auto row = static_cast<Eigen::Index>(i);
                        return RGB(solution.B(row, 0), solution.B(row, 1), solution.B(row, 2));
                    }));

    nlohmann::json j;
    j["scene"] = scene.source;
    j["patches"] = solution.B.rows();
    j["solver"] = solution.solver;
    j["tol"] = o.solver.tol;
    j["converged"] = solution.converged;
    j["iterations"] = solution.iterations;
    j["residual_history"] = solution.residuals;
    j["form_factors"] = o.ff_file.empty() ? nlohmann::json{{"method", o.ff.method}, {"samples", o.ff.samples}, {"seed", o.ff.seed},
                                                           {"reciprocity", o.ff.reciprocity}, {"closure", o.ff.closure}}
                                          : nlohmann::json{{"file", o.ff_file}};
    // Timings go to their own file: everything else is the same bytes for any thread count.
    const nlohmann::json timings = {{"form_factors", ff_seconds}, {"solve", solution.seconds},
                                    {"total", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
    j["energy_balance_watts"] = balance_json(balance, scene, "in a closed scene emitted = absorbed");
    const std::string images = write_pictures(o, scene, mesh, solution.B, dir, j);
    write_text_file(dir / "solution.json", j.dump(2) + "\n");
    write_text_file(dir / "timings.json", nlohmann::json{{"seconds", timings}}.dump(2) + "\n");
    if (!o.common.quiet) {
        std::fprintf(stderr, "%s: %lld patches, solver %s: %s after %d iterations, residual %.3g, %.2f s (form factors %.2f s)\n",
                     scene.source.c_str(), static_cast<long long>(solution.B.rows()), solution.solver.c_str(),
                     solution.converged ? "converged" : "NOT converged", solution.iterations,
                     solution.residuals.empty() ? 0.0 : solution.residuals.back(), solution.seconds, ff_seconds);
        print_balance(balance);
        std::fprintf(stderr, "  wrote %s/{patches.csv, solution.json, timings.json, baked.ply%s}\n", o.output.c_str(), images.c_str());
    }
    fail_if_short(shortfall);
}
}  // namespace

void register_radiosity(CLI::App &app) {
    auto o = std::make_shared<RadiosityOptions>();
    auto *cmd = app.add_subcommand("radiosity", "Solve radiosity (I - rho F) B = E per channel and write the solution");
    cmd->add_option("scene", o->scene, "Built-in scene name or scene file")->required();
    add_mesh_flags(*cmd, o->mesh, " (default: faces as they are)");
    add_solver_flags(*cmd, o->solver);
    cmd->add_option("--max-shots", o->max_shots, "southwell: stop after this many shots")->check(positive());
    cmd->add_option("--unshot", o->unshot_fraction, "southwell: stop when this fraction of the emitted power is unshot")
        ->check(in_range(0.0, 1.0));
    cmd->add_flag("--keep-partial", o->ff.keep_partial,
                  "Keep what a run that stops short has done: on Ctrl-C or SIGTERM during the form factors, the rows computed "
                  "(OUTDIR/F.partial.mtx, marked lambert:partial; exit status 130); where the solve misses --tol or --target-error, "
                  "the result, marked \"converged\": false (exit status 1; without it nothing is written)");
    cmd->add_option("--ff", o->ff_file, "Use this form-factor matrix (Matrix Market, as `lambert formfactor` writes it)");
    cmd->add_option("--ff-row-tolerance", o->ff_row_tolerance,
                    "--ff rows may sum to at most 1 + this (Monte Carlo noise; default 1e-3)")->check(non_negative());
    add_formfactor_flags(*cmd, o->ff);
    cmd->add_option("--spp", o->spp, "Image: samples per pixel, stratified (default 16)")->check(positive());
    cmd->add_option("--filter", o->filter, "Image: reconstruction filter box (1 px, default) or gaussian")
        ->check(CLI::IsMember({"box", "gaussian"}));
    cmd->add_option("--filter-radius", o->filter_radius, "Filter radius in pixels (box 0.5, gaussian 1.5)")->check(filter_width());
    cmd->add_option("--filter-sigma", o->filter_sigma, "Gaussian filter σ in pixels (0.5)")->check(filter_width());
    cmd->add_option("--shading", o->shading, "Image: flat (each patch's B, default) or smooth (interpolated vertex radiosity)")
        ->check(CLI::IsMember({"flat", "smooth"}));
    cmd->add_option("-o,--output", o->output, "Output directory (created if missing)")->required();
    add_common(*cmd, o->common);
    cmd->callback([o] { run(*o); });
}

}  // namespace lambert::cli
