// `lambert formfactor SCENE [--max-edge H | --patches N] [--method hybrid|pairs|rays|adaptive|hemisphere] [--samples N | --tolerance T]
//   [--seed S] [--threads T] [--surfaces [--every-row]] -o F.mtx [--csv patches.csv] [--stderr E.mtx]
//   [--reciprocity average] [--closure scale] [--storage auto|dense|sparse] [--max-memory GB]
//   [--debug-pair i,j]`
#include "cli/commands.h"
#include "cli/distributed.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/ray_scene.h"
#include "formfactor/formfactor.h"

#include <tuple>
#include <chrono>
#include <cstring>
#include <memory>
#include <optional>
#include <cstdio>
#include <sstream>

namespace lambert::cli {

namespace {
struct FormFactorOptions {
    std::string scene;
    MeshFlags mesh;
    FormFactorFlags ff;
    bool surfaces = false, every_row = false;
    std::string output, csv, stderr_path;
    std::string debug_pair;
    CommonOptions common;
};

std::pair<std::uint32_t, std::uint32_t> parse_pair(const std::string &text) {
    std::istringstream in(text);
    long i = -1, j = -1;
    char comma = 0;
    if (!(in >> i >> comma >> j) || comma != ',' || i < 0 || j < 0)
        throw InputError("--debug-pair", "expected two patch ids 'i,j', found '" + text + "'");
    return {static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)};
}

/// The header comment of F.mtx (and, after a first line, of E.mtx).
std::string matrix_comment(const Scene &scene, const FormFactorOptions &o, std::size_t n, const std::string &accuracy,
                           const formfactor::Diagnostics &d, const std::string &corrections) {
    std::ostringstream comment;
    comment << "Lambert form factors F_ij (row i: fraction of the energy leaving patch i that reaches patch j)\n"
            << "scene " << scene.source << ", " << n << " patches, method " << o.ff.method << ", " << accuracy << ", seed " << o.ff.seed << "\n"
            << "raw reciprocity error max " << d.reciprocity_max << " mean " << d.reciprocity_mean << ", absolute max "
            << d.reciprocity_absolute_max << "; row sums min " << d.row_sum_min << " max " << d.row_sum_max << " mean " << d.row_sum_mean << "\n";
    if (!corrections.empty()) comment << "corrections:" << corrections << "\n";
    return comment.str();
}

/// The --csv columns of a computed row: its sky, 1 − its sum, and its errors summed.
std::string sky_cells(double sum, double error) {
    std::ostringstream os;
    os.precision(12);
    os << "," << 1 - sum << "," << error;
    return os.str();
}

void print_wrote_surfaces(const FormFactorOptions &o, const std::filesystem::path &areas) {
    if (o.stderr_path.empty()) std::fprintf(stderr, "wrote %s and %s\n", o.output.c_str(), areas.c_str());
    else std::fprintf(stderr, "wrote %s, %s and %s\n", o.output.c_str(), areas.c_str(), o.stderr_path.c_str());
}

/// The closing lines on stderr: the matrix, its diagnostics, and how the ranks shared it.
void print_summary(const Scene &scene, const PatchMesh &mesh, const FormFactorOptions &o, const std::string &accuracy, std::size_t n,
                   formfactor::Storage storage, std::size_t entries, double seconds, const formfactor::Diagnostics &d, int enclosure,
                   const std::string &corrections, const MpiRows *share) {
    std::fprintf(stderr, "%s: %zu patches, method %s, %s, %s storage, %zu entries, %.2f s\n", scene.source.c_str(), n, o.ff.method.c_str(),
                 accuracy.c_str(), storage == formfactor::Storage::dense ? "dense" : "sparse", entries, seconds);
    const std::size_t left_out = enclosure < 0 ? 0 : mesh.surfaces[static_cast<std::size_t>(enclosure)].patch_count;
    if (left_out < n) {
        std::fprintf(stderr, "  reciprocity |A_i F_ij - A_j F_ji| / max: max %.3g, mean %.3g over the %zu pairs with both entries "
                     "non-zero; / max(A_i, A_j): max %.3g over those and the %zu seen from one side only (before corrections)\n",
                     d.reciprocity_max, d.reciprocity_mean, d.pairs_checked, d.reciprocity_absolute_max, d.pairs_one_sided);
        std::fprintf(stderr, "  row sums: min %.6f, max %.6f, mean %.6f (before corrections)\n", d.row_sum_min, d.row_sum_max, d.row_sum_mean);
    }
    if (enclosure >= 0)
        std::fprintf(stderr, "  %s encloses the rest: its %zu patches' rows were not computed; its entries come from the other "
                     "surfaces' by reciprocity, its own from closure (--every-row computes them)%s\n",
                     mesh.surfaces[static_cast<std::size_t>(enclosure)].name.c_str(), left_out,
                     left_out < n ? "; the figures above leave them out" : "");
    if (!corrections.empty()) std::fprintf(stderr, "  corrections:%s\n", corrections.c_str());
    if (share)
        std::fprintf(stderr, "  %d ranks: the rows stayed on their ranks; rank 0 waited %.3f s for the slowest, then %s them as the ranks "
                     "streamed them, %.3g MB received in %.3f s\n", Ranks::size(), share->wait_seconds(), o.surfaces ? "summed" : "wrote",
                     share->bytes_moved() * 1e-6, share->transfer_seconds());
}

/// Under mpirun the rows stay on their ranks. Their diagnostics are computed where they are
/// (with their transposes) and combined on rank 0 in row order; the corrections run on the
/// ranks' rows (each rank sends its entries to the ranks of their transposes, and the closure's
/// scale factors are shared each step); rank 0 writes the patch matrix as the ranks stream their
/// rows to it, or sums the surface matrix from the rows' sums per surface as they stream in:
/// the same bytes as one process, and no rank holds F.
void write_streamed(const FormFactorOptions &o, const Scene &scene, const PatchMesh &mesh, formfactor::SurfaceRun &run,
                    const MpiRows &share, const std::string &accuracy, std::chrono::steady_clock::time_point start) {
    formfactor::FormFactors &F = run.F;
    auto of_enclosure = [&](std::size_t i) { return run.enclosure >= 0 && mesh.patches[i].surface == static_cast<std::uint32_t>(run.enclosure); };
    const std::vector<formfactor::RowDiagnostics> rows = share.diagnose_rows(F, mesh, run.enclosure);
    formfactor::Diagnostics d;
    if (Ranks::rank() == 0) {
        std::vector<formfactor::RowDiagnostics> counted;
        for (std::size_t i = 0; i < F.size(); ++i)
            if (!of_enclosure(i)) counted.push_back(rows[i]);
        d = formfactor::combine(counted);
    }
    const bool corrections_asked = o.ff.corrects();
    const std::string corrections = corrections_asked ? o.ff.correct(F, mesh, &share) : "";
    // The sky column is 1 − each row's sum as written: after the corrections, summed again.
    std::vector<double> row_sum(F.size()), row_error(F.size());
    for (std::size_t i = 0; i < F.size(); ++i) {
        row_sum[i] = rows.empty() ? 0.0 : rows[i].sum, row_error[i] = rows.empty() ? 0.0 : rows[i].error_sum;
        if (corrections_asked && F.holds(i)) std::tie(row_sum[i], row_error[i]) = F.row_sum(i);
    }
    if (corrections_asked && !o.csv.empty()) share.share_rows(row_sum), share.share_rows(row_error);
    const std::uint64_t entries = share.nonzeros(F);
    std::filesystem::path areas = o.output;
    areas.replace_filename(std::filesystem::path(o.output).stem().string() + "_areas.csv");
    if (o.surfaces) {
        using Part = formfactor::SurfaceSums::Part;
        static_assert(std::is_trivially_copyable_v<Part>);
        formfactor::SurfaceSums sums(mesh, F.errors);
        share.stream_rows(
            [&](std::size_t i, std::vector<char> &out) {
                const std::vector<Part> parts = sums.row_part(F, i);
                const char *p = reinterpret_cast<const char *>(parts.data());
                out.insert(out.end(), p, p + parts.size() * sizeof(Part));
            },
            [&](std::size_t i, const char *data, std::size_t size) {
                std::vector<Part> parts(size / sizeof(Part));
                std::memcpy(parts.data(), data, size);
                sums.add(i, parts);
            });
        if (Ranks::rank() != 0) return;
        formfactor::write_surface_csv(o.output, areas, std::move(sums).finish(run.enclosure, run.enclosure_row_sum), o.stderr_path);
    } else {
        std::unique_ptr<formfactor::MatrixMarketWriter> values, errors;
        if (Ranks::rank() == 0) {
            const std::string comment = matrix_comment(scene, o, F.size(), accuracy, d, corrections);
            values = std::make_unique<formfactor::MatrixMarketWriter>(o.output, F.size(), entries, comment);
            if (!o.stderr_path.empty())
                errors = std::make_unique<formfactor::MatrixMarketWriter>(o.stderr_path, F.size(), entries, "standard errors of\n" + comment);
        }
        share.stream(F, values.get(), errors.get());
        if (Ranks::rank() != 0) return;
        values->commit();
        if (errors) errors->commit();
    }
    if (!o.csv.empty())
        write_patches_csv(o.csv, mesh, ",sky,sky_error", [&](std::size_t i) -> std::string {
            return i < F.size() && !of_enclosure(i) ? sky_cells(row_sum[i], row_error[i]) : ",,";
        });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (o.common.quiet) return;
    if (o.surfaces) print_wrote_surfaces(o, areas);
    print_summary(scene, mesh, o, accuracy, F.size(), F.storage(), entries, seconds, d, run.enclosure, corrections, &share);
}

void run(const FormFactorOptions &o) {
    const auto start = std::chrono::steady_clock::now();
    const Scene scene = load_scene(o.scene);
    const PatchMesh mesh = o.mesh.mesh(scene, o.common.quiet, o.ff.max_memory_gb);
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);

    formfactor::Options options = o.ff.options(!o.common.quiet);
    // Under mpirun the rows stay on the ranks, which correct them together where asked, and
    // stream to rank 0, which writes them or sums the surface matrix.
    const bool corrections_asked = o.ff.corrects();
    std::optional<MpiRows> share;
    if (Ranks::distributed() && o.debug_pair.empty()) {
        if (o.ff.keep_partial) throw InputError("--keep-partial", kNoKeepPartialUnderMpi);
        share.emplace(mesh, options.method, /*keep=*/true);
        options.distribution = &*share;
        options.storage = share->storage(mesh.radiating_patches, options);
        if (!o.common.quiet)
            std::fprintf(stderr, "%s: %d MPI ranks, rows dealt by estimated cost; rank 0 computes %zu of %u rows (%.1f%% of the cost)\n",
                         scene.source.c_str(), Ranks::size(), share->rows_here(), mesh.radiating_patches, 100 * share->cost_share_here());
    }
    const int samples = options.samples > 0 ? options.samples : formfactor::default_samples(options.method);
    std::ostringstream accuracy_text;
    const bool deterministic = options.method == formfactor::Method::adaptive || options.method == formfactor::Method::hemisphere;
    if (deterministic) accuracy_text << "tolerance " << formfactor::tolerance_of(options);
    else accuracy_text << "samples " << samples;
    const std::string accuracy = accuracy_text.str();

    if (!o.debug_pair.empty()) {
        if (Ranks::rank() != 0) return;  // one rank prints it
        const auto [i, j] = parse_pair(o.debug_pair);
        if (i >= mesh.radiating_patches || j >= mesh.radiating_patches)
            throw InputError("--debug-pair", "patch ids must be below " + std::to_string(mesh.radiating_patches));
        formfactor::PairDebug debug;
        const formfactor::Estimate e = formfactor::estimate_pair(mesh, i, j, rays, options, &debug);
        const Patch &pi = mesh.patches[i], &pj = mesh.patches[j];
        std::printf("pair %u → %u (%s → %s), method %s, seed %llu\n", i, j, mesh.surfaces[pi.surface].name.c_str(),
                    mesh.surfaces[pj.surface].name.c_str(), o.ff.method.c_str(), static_cast<unsigned long long>(o.ff.seed));
        std::printf("  A_i = %.9g, A_j = %.9g, centroid distance %.9g\n", pi.area, pj.area, glm::length(pi.centroid - pj.centroid));
        if (debug.culled) std::printf("  culled: one patch is entirely behind the other's plane, F = 0 exactly\n");
        const char *outer = debug.outer_is_j ? "A_j (the smaller)" : "A_i";
        if (options.method == formfactor::Method::adaptive && !debug.culled) {
            std::printf("  outer integral over %s; unoccluded F = %.12g (exact inner integral)\n", outer, debug.unoccluded);
            std::printf("  patches reaching into the shaft: %d; %s\n", debug.occluders,
                        debug.occluders ? "visible part of the receiver clipped per Gauss point" : "nothing can block: unoccluded rule");
            if (debug.umbra)
                std::printf("  the blockers' umbrae (what each hides from every corner of the outer patch) cover the receiver: F = 0 exactly\n");
            else
                std::printf("  Gauss points per region: %d × %d; regions at the end: %d (tolerance %.3g relative)\n", debug.quadrature_order,
                            debug.quadrature_order, debug.regions, formfactor::tolerance_of(options));
        } else if (options.method == formfactor::Method::hemisphere) {
            std::printf("  row %u by exact hidden-surface removal from 2 × 2 Gauss points per region of A_i; regions at the end: %d;\n"
                        "  entries then refined alone: %d (tolerance %.3g on each entry's error estimate)\n", i, debug.regions,
                        debug.refined, formfactor::tolerance_of(options));
            std::printf("  this entry: %s\n", debug.how.c_str());
        } else if (debug.quadrature_order) {
            std::printf("  Gauss points on A_i: %d × %d; unoccluded F = %.12g (exact inner integral)\n", debug.quadrature_order,
                        debug.quadrature_order, debug.unoccluded);
        }
        if (debug.samples) std::printf("  %s: %d, blocked %d (%.2f%%)\n", options.method == formfactor::Method::pairs ? "point pairs" : "shadow rays",
                                       debug.samples, debug.blocked, 100.0 * debug.blocked / debug.samples);
        if (options.method == formfactor::Method::pairs)
            std::printf("  kernel samples: mean %.9g, standard deviation %.9g\n", debug.kernel_mean, debug.kernel_std);
        std::printf("  F_ij = %.12g ± %.3g (%s)\n", e.value, e.std_error,
                    deterministic ? "error estimate of the adaptive rule" : "standard error");
        return;
    }
    if (o.output.empty()) throw CLI::ValidationError("formfactor", "-o is required (unless --debug-pair)");

    // The surface matrix leaves out the rows of an enclosure around everything else, unless a
    // correction of the patch matrix asks for them (or --every-row does).
    formfactor::SurfaceRun run;
    if (o.surfaces && !corrections_asked) run = formfactor::compute_surfaces(mesh, rays, options, o.every_row);
    else run.F = formfactor::compute(mesh, rays, options);
    formfactor::FormFactors &F = run.F;
    if (share) return write_streamed(o, scene, mesh, run, *share, accuracy, start);
    if (F.partial) hold_interrupt_watchdog();  // writing what --keep-partial keeps
    const formfactor::Diagnostics d = formfactor::diagnose(F, mesh, run.enclosure);
    if (F.partial && o.surfaces) {
        std::fprintf(stderr, "%s: --keep-partial keeps a partial .mtx matrix, not surface sums: nothing written\n", o.output.c_str());
        throw Interrupted();
    }
    const std::string corrections = F.partial ? std::string() : o.ff.correct(F, mesh);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::ostringstream comment;
    comment << matrix_comment(scene, o, F.size(), accuracy, d, corrections);
    if (F.partial) comment << partial_rows_comment(F, "--keep-partial");

    if (o.surfaces) {
        const formfactor::SurfaceMatrix S = corrections_asked ? formfactor::aggregate_surfaces(F, mesh) : run.S;
        std::filesystem::path areas = o.output;
        areas.replace_filename(std::filesystem::path(o.output).stem().string() + "_areas.csv");
        formfactor::write_surface_csv(o.output, areas, S, o.stderr_path);
        if (!o.common.quiet) print_wrote_surfaces(o, areas);
    } else {
        formfactor::write_matrix_market(o.output, F, false, comment.str());
        if (!o.stderr_path.empty()) formfactor::write_matrix_market(o.stderr_path, F, true, "standard errors of\n" + comment.str());
    }
    if (!o.csv.empty()) {
        // Each patch's sky, 1 − its row's sum, and that row's errors summed; empty for the rows
        // not computed (an enclosure's, obstruction-only patches).
        std::vector<std::uint8_t> computed(F.size(), F.partial ? 0 : 1);
        for (std::uint32_t r : F.rows_done) computed[r] = 1;
        if (run.enclosure >= 0) {
            const PatchSurface &s = mesh.surfaces[static_cast<std::size_t>(run.enclosure)];
            std::fill(computed.begin() + s.first_patch, computed.begin() + s.first_patch + s.patch_count, 0);
        }
        write_patches_csv(o.csv, mesh, ",sky,sky_error", [&](std::size_t i) -> std::string {
            if (i >= F.size() || !computed[i]) return ",,";
            const auto [sum, error] = F.row_sum(i);
            return sky_cells(sum, error);
        });
    }
    if (F.partial) {
        std::fprintf(stderr, "%s: interrupted: wrote the %zu of %zu rows computed (--keep-partial), marked lambert:partial in its header\n",
                     o.output.c_str(), F.rows_done.size(), F.size());
        throw Interrupted();
    }
    if (!o.common.quiet)
        print_summary(scene, mesh, o, accuracy, F.size(), F.storage(), F.nonzeros(), seconds, d, run.enclosure, corrections,
                      nullptr);
}
}  // namespace

void register_formfactor(CLI::App &app) {
    auto o = std::make_shared<FormFactorOptions>();
    auto *cmd = app.add_subcommand("formfactor", "Compute the form-factor (view-factor) matrix of a meshed scene");
    cmd->add_option("scene", o->scene, "Built-in scene name or scene file")->required();
    add_mesh_flags(*cmd, o->mesh, " (default: faces as they are)");
    add_formfactor_flags(*cmd, o->ff);
    cmd->add_flag("--keep-partial", o->ff.keep_partial,
                  "On Ctrl-C or SIGTERM, write the rows computed (marked lambert:partial in the header) instead of nothing; exit status 130");
    auto *surfaces = cmd->add_flag("--surfaces", o->surfaces, "Write the surface-to-surface matrix as CSV to -o, and the areas beside it");
    cmd->add_flag("--every-row", o->every_row,
                  "With --surfaces: compute the rows of a surface that encloses the rest too, instead of taking its entries "
                  "by reciprocity and closure")
        ->needs(surfaces);
    cmd->add_option("-o,--output", o->output, "F.mtx (Matrix Market), or F.csv with --surfaces");
    cmd->add_option("--csv", o->csv, "Patch table id,surface,area,cx,cy,cz,nx,ny,nz");
    cmd->add_option("--stderr", o->stderr_path, "Each entry's error: E.mtx, or with --surfaces a CSV like the matrix's (E.csv)");
    cmd->add_option("--debug-pair", o->debug_pair, "Recompute one entry i,j and print how it was computed");
    add_common(*cmd, o->common);
    cmd->callback([o, cmd] {
        if (cmd->get_option("--method")->count() == 0) {
            const formfactor::Method m = formfactor::default_method(o->surfaces, o->scene);
            o->ff.method = formfactor::method_name(m);
            if (m != formfactor::Method::hybrid && !o->common.quiet)
                std::fprintf(stderr, "%s: --method hemisphere (exact visibility: the default for %s; --method hybrid samples shadows)\n",
                             o->scene.c_str(), o->surfaces ? "--surfaces" : ".vs3 files");
        }
        run(*o);
    });
}

}  // namespace lambert::cli
