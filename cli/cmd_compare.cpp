// `lambert compare SCENE -o OUTDIR [--max-edge H] [--spp N] [--seed S] ...`: radiosity against
// the path tracer (compare/compare.h), and `lambert demo [-o OUTDIR]`, which is compare on the
// built-in Cornell box with settings that finish in about a minute on two cores.
#include "cli/commands.h"
#include "compare/compare.h"
#include "core/error.h"

#include <filesystem>
#include <cstdio>

namespace lambert::cli {

namespace {
struct CompareFlags {
    std::string scene;
    MeshFlags mesh;
    FormFactorFlags ff;
    SolverFlags solver;
    std::string integrator = "path-mis";
    int spp = 128, batches = 32, levels = 3, steps = 6, reference_spp = 0, patch_samples = 256;
    std::vector<int> resolution;
    std::string filter = "box", shading = "flat";
    double filter_radius = 0, filter_sigma = 0;
    bool no_report = false;
    std::string output;
    CommonOptions common;
};

void run(const CompareFlags &f) {
    const Scene scene = load_scene(f.scene);
    compare::Options o;
    o.mesh = f.mesh.meshing();
    if (!f.mesh.given()) o.mesh.max_edge = compare::default_max_edge(scene);
    o.levels = f.levels;
    o.ff = f.ff.options(!f.common.quiet);
    o.solver.solver = f.solver.solver;
    o.solver.tol = f.solver.tol;
    o.solver.max_iterations = f.solver.max_iterations;
    o.hierarchical = f.solver.hierarchical(f.ff, !f.common.quiet);
    o.stochastic = f.solver.stochastic(f.ff, !f.common.quiet);
    o.smooth = f.shading == "smooth";
    o.integrator.integrator = *pathtrace::parse_integrator(f.integrator);
    o.spp = f.spp;
    o.batches = std::min(f.batches, f.spp);
    if (!f.resolution.empty()) o.width = f.resolution[0], o.height = f.resolution[1];
    o.filter = make_filter(f.filter, f.filter_radius, f.filter_sigma);
    o.patch_samples = f.patch_samples;
    o.convergence_steps = f.steps;
    o.reference_spp = f.reference_spp;
    o.seed = f.ff.seed;
    o.threads = f.ff.threads;
    o.progress = !f.common.quiet;
    o.report = !f.no_report;
    // Nothing written on an error: the outputs are written last, each to a temporary name, and
    // an output directory the run made is removed again if it stayed empty.
    std::error_code ec;
    const bool made_dir = !std::filesystem::exists(f.output, ec);
    try {
        compare::run(scene, o, f.output, f.common.quiet ? nullptr : stderr);
    } catch (...) {
        if (made_dir && std::filesystem::is_empty(f.output, ec)) std::filesystem::remove(f.output, ec);
        throw;
    }
    if (!f.common.quiet)
        std::fprintf(stderr, "wrote %s/{report.html, metrics.json, radiosity.exr/png, pathtrace.exr/png, patches.csv, *.npy}\n",
                     f.output.c_str());
}

void add_compare_flags(CLI::App &cmd, CompareFlags &f) {
    add_mesh_flags(cmd, f.mesh, " (default: 1/16 of the scene's bounding-box diagonal); halved at each level");
    add_formfactor_flags(cmd, f.ff);
    add_solver_flags(cmd, f.solver);
    cmd.add_option("--integrator", f.integrator, "Path tracer integrator (default path-mis)")->check(CLI::IsMember(pathtrace::integrator_names()));
    cmd.add_option("--spp", f.spp, "Samples per pixel of both images (default 128)")->check(positive());
    cmd.add_option("--batches", f.batches, "Batches, for the per-pixel variance (default 32)")->check(in_range(2, 1 << 20));
    cmd.add_option("--resolution", f.resolution, "Image size W H (default: the camera's)")->expected(2)->check(positive());
    cmd.add_option("--filter", f.filter, "Reconstruction filter box (default) or gaussian")->check(CLI::IsMember({"box", "gaussian"}));
    cmd.add_option("--filter-radius", f.filter_radius, "Filter radius in pixels")->check(filter_width());
    cmd.add_option("--filter-sigma", f.filter_sigma, "Gaussian filter σ in pixels")->check(filter_width());
    cmd.add_option("--shading", f.shading, "Radiosity image: flat or smooth (default " + f.shading + ")")->check(CLI::IsMember({"flat", "smooth"}));
    cmd.add_option("--patch-samples", f.patch_samples, "Path-traced samples per patch (default 256)")->check(positive());
    cmd.add_option("--levels", f.levels, "Mesh refinement levels h, h/2, ... (default 3)")->check(in_range(1, 6));
    cmd.add_option("--steps", f.steps, "Path tracer convergence: 1, 2, 4, ... spp, this many (default 6)")->check(in_range(2, 16));
    cmd.add_option("--reference-spp", f.reference_spp, "Spp of the convergence study's reference (default 8 × the largest step)")
        ->check(positive());
    cmd.add_flag("--no-report", f.no_report, "Write metrics.json and the images, but not report.html");
    add_common(cmd, f.common);
}
}  // namespace

void register_compare(CLI::App &app) {
    auto f = std::make_shared<CompareFlags>();
    auto *cmd = app.add_subcommand("compare", "Radiosity against the path tracer: metrics with confidence intervals, convergence, report.html");
    cmd->add_option("scene", f->scene, "Built-in scene name or scene file")->required();
    cmd->add_option("-o,--output", f->output, "Output directory (created if missing)")->required();
    add_compare_flags(*cmd, *f);
    cmd->callback([f] { run(*f); });
}

void register_demo(CLI::App &app) {
    auto f = std::make_shared<CompareFlags>();
    // The Cornell box at h = 100, 50, 25 mm (448, 1793 and 7025 patches): --solver auto solves the
    // first two densely (form factors by ray shooting) and the last hierarchically, whose leaf
    // elements the radiosity image shows, smooth-shaded, beside the path tracer's at 256 spp;
    // 1024 path-traced samples per patch. About 35 s on two cores.
    f->scene = "cornell";
    f->mesh.max_edge = 100;
    f->ff.method = "rays";
    f->spp = 256;
    f->patch_samples = 1024;
    f->shading = "smooth";
    f->output = "demo";
    auto *cmd = app.add_subcommand("demo", "`compare` on the built-in Cornell box with defaults that take about a minute");
    cmd->add_option("-o,--output", f->output, "Output directory (default demo/)");
    add_compare_flags(*cmd, *f);
    cmd->callback([f] { run(*f); });
}

}  // namespace lambert::cli
