// `lambert radiosity SCENE [--max-edge H | --patches N] [--solver S] [--tol T] [--ff F.mtx]
//   [form-factor flags] -o OUTDIR`: solves (I − ρF) B = E and writes OUTDIR/patches.csv,
//   OUTDIR/solution.json, OUTDIR/baked.ply and, with a camera, OUTDIR/image.exr and image.png.
#include "cli/commands.h"
#include "core/error.h"
#include "core/image.h"
#include "core/interrupt.h"
#include "core/output_file.h"
#include "core/ray_scene.h"
#include "formfactor/formfactor.h"
#include "radiosity/radiosity.h"
#include "radiosity/render.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace lambert::cli {

namespace {
struct RadiosityOptions {
    std::string scene;
    MeshFlags mesh;
    FormFactorFlags ff;
    std::string solver = "direct";
    double tol = 1e-6;
    int max_iterations = 10000, max_shots = 0;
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
    formfactor::FormFactors F;
    F.sparse_F_ = formfactor::read_matrix_market(path, /*form_factors=*/true);
    if (F.sparse_F_.rows() != static_cast<Eigen::Index>(n) || F.sparse_F_.cols() != static_cast<Eigen::Index>(n))
        throw InputError(path, std::to_string(F.sparse_F_.rows()) + " × " + std::to_string(F.sparse_F_.cols()) +
                                   " matrix, but the scene has " + std::to_string(n) +
                                   " radiating patches (expected the --max-edge or --patches F was computed with)");
    for (Eigen::Index i = 0; i < F.sparse_F_.rows(); ++i) {
        const double sum = F.sparse_F_.row(i).sum();
        if (sum > 1 + row_tolerance)
            throw InputError(path, "row " + std::to_string(i + 1) + " sums to " + std::to_string(sum) + " (expected at most 1 + " +
                                       std::to_string(row_tolerance) + ": a patch cannot send out more than it emits; see --ff-row-tolerance)");
    }
    F.sparse_E_ = F.sparse_F_;
    for (Eigen::Index k = 0; k < F.sparse_E_.nonZeros(); ++k) F.sparse_E_.valuePtr()[k] = 0;
    F.n_ = n;
    return F;
}

void write_baked_ply(const std::filesystem::path &path, const PatchMesh &mesh, const radiosity::Radiosity &B) {
    // Vertex colours: radiance L = B/π averaged (area-weighted) over the adjacent patches of the
    // same surface only, so colours never bleed across creases or between surfaces; tone-mapped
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
    // One baked vertex per (surface, vertex), coloured by that surface's vertex radiosity.
    const auto corners = radiosity::corner_radiosity(mesh, B);
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> vertex_of;
    std::vector<Point3> points;
    std::vector<Eigen::RowVector3d> colour;
    std::vector<std::array<std::uint32_t, 4>> faces(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        const Patch &p = mesh.patches[i];
        for (int k = 0; k < p.vertex_count(); ++k) {
            const auto [it, inserted] = vertex_of.emplace(std::make_pair(p.surface, p.v[k]), static_cast<std::uint32_t>(points.size()));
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

void run(const RadiosityOptions &o) {
    const auto start = std::chrono::steady_clock::now();
    const Scene scene = load_scene(o.scene);
    if (!scene.has_emitter())
        throw InputError(scene.source, "no surface emits light (expected a material with E > 0): radiosity would be zero everywhere");
    const PatchMesh mesh = mesh_scene(scene, o.mesh.meshing());
    const std::filesystem::path dir(o.output);
    if (!std::filesystem::is_directory(dir) && !std::filesystem::create_directory(dir))
        throw InputError(o.output, "cannot create the output directory");

    formfactor::FormFactors F;
    double ff_seconds = 0;
    const auto ff_start = std::chrono::steady_clock::now();
    if (!o.ff_file.empty()) {
        F = load_ff(o.ff_file, mesh.radiating_patches, o.ff_row_tolerance);
    } else {
        const auto quads = mesh.index_quads();
        const RayScene rays(mesh.vertices, quads);
        F = formfactor::compute(mesh, rays, o.ff.options(!o.common.quiet));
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
        o.ff.correct(F, mesh);
    }
    ff_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ff_start).count();

    const radiosity::System system = radiosity::make_system(mesh, F);
    radiosity::Options ro;
    ro.solver = o.solver;
    ro.tol = o.tol;
    ro.max_iterations = o.max_iterations;
    ro.max_shots = o.max_shots;
    ro.unshot_fraction = o.unshot_fraction;
    const radiosity::Solution solution = radiosity::solve(system, ro);
    const double m2 = scene.meters_per_unit * scene.meters_per_unit;
    const radiosity::EnergyBalance balance = radiosity::energy_balance(system, solution.B, m2);

    write_text_file(dir / "patches.csv", patch_table_csv(mesh, [&](std::size_t i) {
                        const auto row = static_cast<Eigen::Index>(i);
                        return RGB(solution.B(row, 0), solution.B(row, 1), solution.B(row, 2));
                    }));

    auto rgb = [](const RGB &v) { return nlohmann::json::array({v.x, v.y, v.z}); };
    nlohmann::json j;
    j["scene"] = scene.source;
    j["patches"] = solution.B.rows();
    j["solver"] = solution.solver;
    j["tol"] = o.tol;
    j["converged"] = solution.converged;
    j["iterations"] = solution.iterations;
    j["residual_history"] = solution.residuals;
    j["form_factors"] = o.ff_file.empty() ? nlohmann::json{{"method", o.ff.method}, {"samples", o.ff.samples}, {"seed", o.ff.seed},
                                                           {"reciprocity", o.ff.reciprocity}, {"closure", o.ff.closure}}
                                          : nlohmann::json{{"file", o.ff_file}};
    // Timings go to their own file: everything else is the same bytes for any thread count.
    const nlohmann::json timings = {{"form_factors", ff_seconds}, {"solve", solution.seconds},
                                    {"total", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
    j["energy_balance_watts"] = {{"emitted", rgb(balance.emitted)}, {"absorbed", rgb(balance.absorbed)}, {"escaped", rgb(balance.escaped)},
                                 {"note", "areas in m² (scene length unit " + scene.length_unit + "); in a closed scene emitted = absorbed"}};
    write_baked_ply(dir / "baked.ply", mesh, solution.B);
    std::string images;
    if (scene.camera) {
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
        const Image image = radiosity::render_solution(mesh, rays, *scene.camera, solution.B, render).image;
        write_image(dir / "image.exr", image);
        write_image(dir / "image.png", image);
        images = ", image.exr, image.png";
        j["image"] = {{"spp", o.spp}, {"filter", o.filter}, {"shading", o.shading}, {"width", image.width}, {"height", image.height}};
    } else if (!o.common.quiet) {
        std::fprintf(stderr, "%s: note: the scene has no camera, so no image is rendered\n", scene.source.c_str());
    }
    write_text_file(dir / "solution.json", j.dump(2) + "\n");
    write_text_file(dir / "timings.json", nlohmann::json{{"seconds", timings}}.dump(2) + "\n");
    if (!o.common.quiet) {
        std::fprintf(stderr, "%s: %lld patches, solver %s: %s after %d iterations, residual %.3g, %.2f s (form factors %.2f s)\n",
                     scene.source.c_str(), static_cast<long long>(solution.B.rows()), solution.solver.c_str(),
                     solution.converged ? "converged" : "NOT converged", solution.iterations,
                     solution.residuals.empty() ? 0.0 : solution.residuals.back(), solution.seconds, ff_seconds);
        std::fprintf(stderr, "  power (W, r g b): emitted %.6g %.6g %.6g, absorbed %.6g %.6g %.6g, escaped %.6g %.6g %.6g\n",
                     balance.emitted.x, balance.emitted.y, balance.emitted.z, balance.absorbed.x, balance.absorbed.y, balance.absorbed.z,
                     balance.escaped.x, balance.escaped.y, balance.escaped.z);
        std::fprintf(stderr, "  wrote %s/{patches.csv, solution.json, timings.json, baked.ply%s}\n", o.output.c_str(), images.c_str());
    }
    if (!solution.converged) throw ResourceError("solver " + solution.solver + " did not reach --tol " + std::to_string(o.tol) +
                                                 " in its iteration limit (raise --max-iterations)");
}
}  // namespace

void register_radiosity(CLI::App &app) {
    auto o = std::make_shared<RadiosityOptions>();
    std::string solver_help = "Solver:";
    std::vector<std::string> names;
    for (const radiosity::SolverInfo &s : radiosity::solvers()) {
        solver_help += std::string("\n  ") + s.name + ": " + s.description;
        names.push_back(s.name);
    }
    auto *cmd = app.add_subcommand("radiosity", "Solve radiosity (I - rho F) B = E per channel and write the solution");
    cmd->add_option("scene", o->scene, "Built-in scene name or scene file")->required();
    add_mesh_flags(*cmd, o->mesh, " (default: faces as they are)");
    cmd->add_option("--solver", o->solver, solver_help)->check(CLI::IsMember(names));
    cmd->add_option("--tol", o->tol, "Relative residual to stop at (default 1e-6)")->check(CLI::PositiveNumber);
    cmd->add_option("--max-iterations", o->max_iterations, "Iteration limit (default 10000)")->check(CLI::PositiveNumber);
    cmd->add_option("--max-shots", o->max_shots, "southwell: stop after this many shots")->check(CLI::PositiveNumber);
    cmd->add_option("--unshot", o->unshot_fraction, "southwell: stop when this fraction of the emitted power is unshot")
        ->check(CLI::Range(0.0, 1.0));
    cmd->add_flag("--keep-partial", o->ff.keep_partial,
                  "On Ctrl-C or SIGTERM during the form factors, write the rows computed to OUTDIR/F.partial.mtx (marked lambert:partial); exit status 130");
    cmd->add_option("--ff", o->ff_file, "Use this form-factor matrix (Matrix Market, as `lambert formfactor` writes it)");
    cmd->add_option("--ff-row-tolerance", o->ff_row_tolerance,
                    "--ff rows may sum to at most 1 + this (Monte Carlo noise; default 1e-3)")->check(CLI::NonNegativeNumber);
    add_formfactor_flags(*cmd, o->ff);
    cmd->add_option("--spp", o->spp, "Image: samples per pixel, stratified (default 16)")->check(CLI::PositiveNumber);
    cmd->add_option("--filter", o->filter, "Image: reconstruction filter box (1 px, default) or gaussian")
        ->check(CLI::IsMember({"box", "gaussian"}));
    cmd->add_option("--filter-radius", o->filter_radius, "Filter radius in pixels (box 0.5, gaussian 1.5)")->check(CLI::PositiveNumber);
    cmd->add_option("--filter-sigma", o->filter_sigma, "Gaussian filter σ in pixels (0.5)")->check(CLI::PositiveNumber);
    cmd->add_option("--shading", o->shading, "Image: flat (each patch's B, default) or smooth (interpolated vertex radiosity)")
        ->check(CLI::IsMember({"flat", "smooth"}));
    cmd->add_option("-o,--output", o->output, "Output directory (created if missing)")->required();
    add_common(*cmd, o->common);
    cmd->callback([o] { run(*o); });
}

}  // namespace lambert::cli
