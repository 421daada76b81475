// Flags shared by several subcommands.
#include "cli/commands.h"
#include "core/csv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <thread>

namespace lambert::cli {

namespace {

/// A check of a number: `expected` says what it must be, `ok` decides for a finite value.
CLI::Validator number_check(std::string expected, std::function<bool(double)> ok) {
    return CLI::Validator(
        [expected, ok](std::string &text) -> std::string {
            char *end = nullptr;
            const double x = std::strtod(text.c_str(), &end);
            if (text.empty() || *end != '\0' || !std::isfinite(x) || !ok(x)) return "'" + text + "' is not " + expected;
            return {};
        },
        expected);
}

}  // namespace

CLI::Validator positive() { return number_check("a finite number > 0", [](double x) { return x > 0; }); }
CLI::Validator non_negative() { return number_check("a finite number >= 0", [](double x) { return x >= 0; }); }
CLI::Validator thread_count() {
    return CLI::Validator(
        [](std::string &text) -> std::string {
            char *end = nullptr;
            const long n = std::strtol(text.c_str(), &end, 10);
            if (text.empty() || *end != '\0' || n < 0) return "'" + text + "' is not a whole number >= 0 (0: all cores)";
            // More threads than the machine runs at once change nothing (the bits are the same
            // for any count) but TBB's own complaint: use what there is, and say so.
            const long cores = std::max(1u, std::thread::hardware_concurrency());
            if (n > cores) {
                std::fprintf(stderr, "warning: --threads %ld: this machine runs %ld at once; using %ld\n", n, cores, cores);
                text = std::to_string(cores);
            }
            return {};
        },
        "a whole number >= 0");
}
CLI::Validator filter_width() {
    return number_check("a finite number in (0, 64] pixels (each sample reaches (2r + 1)^2 pixels)", [](double x) { return x > 0 && x <= 64; });
}
CLI::Validator in_range(double lo, double hi) {
    std::ostringstream os;
    os << "a finite number in [" << lo << ", " << hi << "]";
    return number_check(os.str(), [lo, hi](double x) { return x >= lo && x <= hi; });
}

MeshingOptions MeshFlags::meshing() const {
    MeshingOptions m{max_edge, patches};
    if (!given()) m.max_edge = std::numeric_limits<double>::infinity();  // faces as they are
    return m;
}

PatchMesh MeshFlags::mesh(const Scene &scene, bool quiet, double max_memory_gb) const {
    MeshingOptions options = meshing();
    options.max_memory = static_cast<std::size_t>(max_memory_gb * 1e9);
    PatchMesh mesh = mesh_scene(scene, options);
    std::size_t faces = 0;
    for (const Surface &s : scene.surfaces) faces += s.faces.size();
    if (!given() && !quiet && mesh.patches.size() != faces)
        std::fprintf(stderr,
                     "%s: %zu faces meshed as %zu patches: faces were split where a corner of another face lies on their edge (so that "
                     "patches meet edge to edge) or where they have more than four corners; patch ids are not face numbers (--csv maps "
                     "each patch to its surface)\n",
                     scene.source.c_str(), faces, mesh.patches.size());
    return mesh;
}

void add_mesh_flags(CLI::App &cmd, MeshFlags &f, const std::string &default_text) {
    auto *max_edge = cmd.add_option("--max-edge", f.max_edge, "Longest patch edge, in scene units" + default_text)->check(positive());
    auto *patches = cmd.add_option("--patches", f.patches, "About this many patches in all")->check(positive());
    max_edge->excludes(patches);
}

formfactor::Options FormFactorFlags::options(bool progress) const {
    formfactor::Options o;
    o.method = *formfactor::parse_method(method);
    o.samples = samples;
    o.tolerance = tolerance;
    o.seed = seed;
    o.threads = threads;
    o.storage = storage == "dense" ? formfactor::Storage::dense : storage == "sparse" ? formfactor::Storage::sparse : formfactor::Storage::automatic;
    o.max_memory = static_cast<std::size_t>(max_memory_gb * 1e9);
    o.progress = progress;
    o.keep_partial = keep_partial;
    return o;
}

radiosity::HierarchicalOptions SolverFlags::hierarchical(const FormFactorFlags &ff, bool progress) const {
    radiosity::HierarchicalOptions h;
    h.epsilon = epsilon;
    h.min_area = min_area;
    h.tol = tol;
    h.max_iterations = max_iterations;
    h.max_passes = max_passes;
    h.seed = ff.seed;
    h.threads = ff.threads;
    h.progress = progress;
    h.max_memory = static_cast<std::size_t>(ff.max_memory_gb * 1e9);
    return h;
}

void add_solver_flags(CLI::App &cmd, SolverFlags &f) {
    std::string help = "Solver (default auto: direct up to " + std::to_string(radiosity::kAutoDenseLimit) +
                       " patches, hierarchical beyond; said on stderr):";
    std::vector<std::string> names;
    for (const radiosity::SolverInfo &s : radiosity::solvers()) {
        help += std::string("\n  ") + s.name + ": " + s.description;
        names.push_back(s.name);
    }
    help += "\n  hierarchical: hierarchical radiosity with clustering, no matrix (--epsilon, --min-area): links between clusters "
            "of patches and elements split on demand, for meshes of 1e5-1e6 patches";
    names.push_back("hierarchical");
    help += "\n  stochastic-jacobi: Monte Carlo shooting, no matrix (--rays, --target-error): incremental then regular iterations, "
            "per-patch standard errors from independent batches";
    help += "\n  random-walk: Monte Carlo random walks from the emitters (collision estimator), the independent cross-check";
    names.push_back("stochastic-jacobi");
    names.push_back("random-walk");
    names.push_back("auto");
    cmd.add_option("--solver", f.solver, help)->check(CLI::IsMember(names));
    cmd.add_option("--tol", f.tol, "Relative residual to stop at (default 1e-6)")->check(positive());
    cmd.add_option("--max-iterations", f.max_iterations, "Iteration limit (default 10000)")->check(positive());
    cmd.add_option("--epsilon", f.epsilon,
                   "hierarchical: a link may err by at most this fraction of the emitted power per radiating area (default 3e-2; smaller is finer)")
        ->check(positive());
    cmd.add_option("--min-area", f.min_area, "hierarchical: smallest element, in scene units^2 (default 1e-4 of the radiating area)")
        ->check(positive());
    cmd.add_option("--max-passes", f.max_passes, "hierarchical: refinement passes at most (default 8)")->check(positive());
    cmd.add_option("--rays", f.rays,
                   "stochastic: rays in all (default " + std::to_string(radiosity::kDefaultRaysPerPatch) +
                       " per patch, at least 4194304); with --target-error, the batches' size comes from it")
        ->check(positive());
    cmd.add_option("--target-error", f.target_error,
                   "stochastic: run batches until the estimated relative RMS error (area-weighted) is at most this, e.g. 0.01")
        ->check(in_range(0.0, 1.0).description("in (0, 1)"));
    cmd.add_option("--ray-batches", f.ray_batches,
                   "stochastic: independent batches (at least, with --target-error; default 8): each patch's standard error is their spread")
        ->check(in_range(2, 100000));
    cmd.add_option("--max-batches", f.max_batches, "stochastic, with --target-error: give up after this many batches (default 10000)")
        ->check(in_range(2, 100000000));
}

radiosity::StochasticOptions SolverFlags::stochastic(const FormFactorFlags &ff, bool progress) const {
    radiosity::StochasticOptions s;
    s.method = solver;
    s.rays = rays;
    s.target_error = target_error;
    s.batches = ray_batches;
    s.max_batches = max_batches;
    s.seed = ff.seed;
    s.threads = ff.threads;
    s.progress = progress;
    return s;
}

std::string FormFactorFlags::correct(formfactor::FormFactors &F, const PatchMesh &mesh, const formfactor::RowDistribution *rows) const {
    std::string warning;
    const std::string done = formfactor::correct(F, mesh, reciprocity == "average", closure == "scale", warning, rows);
    if (!warning.empty()) std::fprintf(stderr, "warning: %s\n", warning.c_str());
    return done;
}

void add_formfactor_flags(CLI::App &cmd, FormFactorFlags &f) {
    cmd.add_option("--method", f.method, "hybrid (default; formfactor with --surfaces or a .vs3 file: hemisphere): Gauss points, exact point-to-polygon factor, shadow rays; "
                                         "pairs: stratified point pairs; rays: cosine-weighted ray shooting; "
                                         "adaptive: exact visibility by clipping the occluders, adaptive to --tolerance (no random numbers); "
                                         "hemisphere: whole rows, exact hidden-surface removal from every Gauss point, adaptive to --tolerance")
        ->check(CLI::IsMember({"hybrid", "pairs", "rays", "adaptive", "hemisphere"}));
    cmd.add_option("--tolerance", f.tolerance, "adaptive: relative error target per entry (default 1e-5); "
                                               "hemisphere: absolute target of each entry's error estimate (default 3e-4)")
        ->check(in_range(1e-12, 1.0));
    cmd.add_option("--samples", f.samples, "hybrid: shadow rays per Gauss point (16); pairs: point pairs per pair (256); "
                                           "rays: rays per patch (4096)")
        ->check(positive());
    cmd.add_option("--seed", f.seed, "Random seed (default 0)")->check(non_negative());
    cmd.add_option("--threads", f.threads, "Threads (default: all cores)")->transform(thread_count());
    cmd.add_option("--reciprocity", f.reciprocity, "none (default) or average: A_i F_ij = A_j F_ji by averaging")
        ->check(CLI::IsMember({"none", "average"}));
    cmd.add_option("--closure", f.closure, "none (default) or scale: closed enclosures, rows sum to 1 keeping reciprocity")
        ->check(CLI::IsMember({"none", "scale"}));
    cmd.add_option("--storage", f.storage, "auto (default: dense while it fits), dense or sparse")
        ->check(CLI::IsMember({"auto", "dense", "sparse"}));
    cmd.add_option("--max-memory", f.max_memory_gb, "Memory budget in GB (default: 80% of what is available)")->check(positive());
}

std::string partial_rows_comment(const formfactor::FormFactors &F, const std::string &what) {
    std::string out = "lambert:partial interrupted: " + std::to_string(F.rows_done.size()) + " of " + std::to_string(F.size()) +
                      " rows computed (" + what + "); the others are empty. Rows computed (1-based):\n";
    for (std::size_t k = 0; k < F.rows_done.size(); ++k)
        out += std::to_string(F.rows_done[k] + 1) + ((k + 1) % 20 && k + 1 < F.rows_done.size() ? " " : "\n");
    return out;
}

std::string patch_table_csv(const PatchMesh &mesh, const std::function<RGB(std::size_t)> &B,
                            const std::function<RGB(std::size_t)> &stderr_of) {
    std::ostringstream csv;
    csv << "id,surface,area,B_r,B_g,B_b,E_r,E_g,E_b,rho_r,rho_g,rho_b" << (stderr_of ? ",stderr_r,stderr_g,stderr_b" : "") << "\n";
    // Every number in its shortest exact form: the file reads back as the same doubles.
    auto put = [&csv](const RGB &v) {
        for (int c = 0; c < 3; ++c) csv << "," << csv_number(v[c]);
    };
    for (std::size_t i = 0; i < mesh.radiating_patches; ++i) {
        const Patch &p = mesh.patches[i];
        const Material &m = mesh.surfaces[p.surface].material;
        csv << i << "," << csv_field(mesh.surfaces[p.surface].name) << "," << csv_number(p.area);
        put(B(i));
        put(m.E);
        put(m.rho);
        if (stderr_of) put(stderr_of(i));
        csv << "\n";
    }
    return csv.str();
}

}  // namespace lambert::cli
