// The form-factor matrix: rows computed in parallel (each row writes only its own slot, so the
// result does not depend on the thread count), dense while it fits the memory budget, sparse
// beyond; reciprocity and closure diagnostics and corrections; aggregation to surfaces.
#include "core/check.h"
#include "core/error.h"
#include "core/memory.h"
#include "core/progress.h"
#include "formfactor/estimators.h"

#include <tbb/parallel_for.h>

#include "core/interrupt.h"
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <stdexcept>

namespace lambert::formfactor {

const char *method_name(Method m) {
    switch (m) {
        case Method::hybrid: return "hybrid";
        case Method::pairs: return "pairs";
        case Method::rays: return "rays";
        case Method::adaptive: return "adaptive";
        case Method::hemisphere: return "hemisphere";
    }
    return "?";
}

std::optional<Method> parse_method(const std::string &name) {
    for (Method m : {Method::hybrid, Method::pairs, Method::rays, Method::adaptive, Method::hemisphere})
        if (name == method_name(m)) return m;
    return std::nullopt;
}

Method default_method(bool surface_matrix, const std::string &scene_source) {
    const std::string vs3 = ".vs3";
    const bool view3d = scene_source.size() >= vs3.size() && scene_source.compare(scene_source.size() - vs3.size(), vs3.size(), vs3) == 0;
    return surface_matrix || view3d ? Method::hemisphere : Method::hybrid;
}

FormFactors from_matrix(Eigen::SparseMatrix<double, Eigen::RowMajor> M, std::size_t n, const std::string &where, double row_tolerance) {
    if (M.rows() != static_cast<Eigen::Index>(n) || M.cols() != static_cast<Eigen::Index>(n))
        throw InputError(where, std::to_string(M.rows()) + " × " + std::to_string(M.cols()) + " matrix, but the scene has " +
                                    std::to_string(n) + " radiating patches (expected the --max-edge or --patches F was computed with)");
    M.makeCompressed();
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
        double sum = 0;
        for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(M, i); it; ++it) {
            if (!std::isfinite(it.value()) || it.value() < 0)
                throw InputError(where, "entry (" + std::to_string(i + 1) + ", " + std::to_string(it.col() + 1) + ") is " +
                                            std::to_string(it.value()) + " (expected a form factor: finite and >= 0)");
            sum += it.value();
        }
        if (sum > 1 + row_tolerance)
            throw InputError(where, "row " + std::to_string(i + 1) + " sums to " + std::to_string(sum) + " (expected at most 1 + " +
                                        std::to_string(row_tolerance) + ": a patch cannot send out more than it emits; see --ff-row-tolerance)");
    }
    FormFactors F;
    F.sparse_E_ = M;
    for (Eigen::Index k = 0; k < F.sparse_E_.nonZeros(); ++k) F.sparse_E_.valuePtr()[k] = 0;
    F.sparse_F_ = std::move(M);
    F.n_ = n;
    return F;
}

std::string correct(FormFactors &F, const PatchMesh &mesh, bool average, bool scale, std::string &warning, const RowDistribution *rows) {
    std::string done;
    if (average) {
        average_reciprocity(F, mesh, rows);
        done += " reciprocity averaged;";
    }
    if (scale) {
        // The row sums as diagnose() takes them (min and max are exact, wherever each row is).
        double lo = 1e300, hi = -1e300;
        for (std::size_t i = 0; i < F.size(); ++i) {
            if (!F.holds(i)) continue;
            const double sum = F.row_sum(i).first;
            lo = std::min(lo, sum), hi = std::max(hi, sum);
        }
        if (!F.holds_every_row()) lo = -rows->largest(-lo), hi = rows->largest(hi);
        if (F.size() == 0) lo = hi = 0;
        if (std::max(std::abs(hi - 1), std::abs(lo - 1)) > 0.05) {
            char text[160];
            std::snprintf(text, sizeof text, "row sums range over [%.4f, %.4f]: is the scene a closed enclosure? scaling anyway", lo, hi);
            warning = text;
        }
        done += " closure scaled (" + std::to_string(scale_closure(F, mesh, 1e-12, rows)) + " iterations);";
    }
    return done;
}

std::vector<double> row_costs(const PatchMesh &mesh, Method method) {
    const std::size_t n = mesh.radiating_patches;
    const std::size_t stride = std::max<std::size_t>(1, n / 256);
    std::vector<double> cost(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Patch &p = mesh.patches[i];
        std::size_t front = 0, sampled = 0;
        for (std::size_t j = i % stride; j < n; j += stride, ++sampled)
            front += glm::dot(mesh.patches[j].centroid - p.centroid, p.normal) > 0;
        cost[i] = (1.0 + static_cast<double>(front)) / (1.0 + static_cast<double>(sampled));
        if (method == Method::adaptive) cost[i] *= static_cast<double>(n - i);
    }
    return cost;
}

std::vector<std::uint32_t> deal_rows(const std::vector<double> &costs, std::uint32_t processes) {
    // 16 blocks per process of about equal estimated cost, dealt round-robin: an estimate that is
    // off for one part of the scene (rows of a surface whose shadows cost more) is shared out.
    const std::size_t blocks = std::max<std::size_t>(1, std::min<std::size_t>(costs.size(), 16 * std::size_t{processes}));
    double total = 0;
    for (double c : costs) total += c;
    std::vector<std::uint32_t> owner(costs.size());
    double before = 0;
    for (std::size_t i = 0; i < costs.size(); ++i) {
        // The row goes to the block its cost's midpoint falls in.
        const double mid = total > 0 ? (before + 0.5 * costs[i]) / total : (i + 0.5) / costs.size();
        const std::size_t block = std::min(blocks - 1, static_cast<std::size_t>(mid * blocks));
        owner[i] = static_cast<std::uint32_t>(block % processes);
        before += costs[i];
    }
    return owner;
}

int default_samples(Method m) {
    switch (m) {
        case Method::hybrid: return 16;
        case Method::pairs: return 256;
        case Method::rays: return 4096;
        case Method::adaptive:
        case Method::hemisphere: return 0;  // deterministic: --tolerance sets its accuracy
    }
    return 0;
}

double default_tolerance(Method m) {
    switch (m) {
        case Method::adaptive: return 1e-5;
        case Method::hemisphere: return 3e-4;
        default: return 0;
    }
}

double tolerance_of(const Options &options) { return options.tolerance > 0 ? options.tolerance : default_tolerance(options.method); }

double FormFactors::value(std::size_t i, std::size_t j) const {
    LAMBERT_CHECK(holds(i));
    return storage() == Storage::dense ? dense_F_(dense_row(i), static_cast<Eigen::Index>(j))
                                       : sparse_F_.coeff(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
}

double FormFactors::std_error(std::size_t i, std::size_t j) const {
    LAMBERT_CHECK(holds(i));
    return storage() == Storage::dense ? dense_E_(dense_row(i), static_cast<Eigen::Index>(j))
                                       : sparse_E_.coeff(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
}

Storage storage_for(std::size_t n, const Options &options) {
    if (options.storage != Storage::automatic) return options.storage;
    const double dense_bytes = 2.0 * double(n) * double(n) * sizeof(double);
    return dense_bytes <= double(memory_budget(options.max_memory)) / 2 ? Storage::dense : Storage::sparse;
}

std::size_t FormFactors::nonzeros() const {
    std::size_t count = 0;
    for (std::size_t i = 0; i < n_; ++i) for_each_in_row(i, [&](std::size_t, double, double) { ++count; });
    return count;
}

namespace {

/// Whether patch i belongs to surface s (an index into mesh.surfaces; −1: none).
bool of_surface(const PatchMesh &mesh, std::size_t i, int s) { return s >= 0 && mesh.patches[i].surface == static_cast<std::uint32_t>(s); }

/// compute(), leaving out the rows of the patches of surface `left_out` (−1: none), an
/// enclosure (compute_surfaces); with `hemisphere` the other rows then lump its patches where
/// every other patch can block.
FormFactors compute_rows(const PatchMesh &mesh, const PatchGeometry &geometry, const Visibility &visibility, const Options &options,
                         int left_out) {
    const std::size_t n = mesh.radiating_patches;
    const std::size_t rows_to_do = n - (left_out < 0 ? 0 : mesh.surfaces[static_cast<std::size_t>(left_out)].patch_count);
    // hemisphere: where every other patch can block, the other rows give the enclosure's patches
    // as one entry (hemisphere_row), at its first patch.
    std::pair<std::uint32_t, std::uint32_t> lumped{0, 0};
    if (left_out >= 0 && options.method == Method::hemisphere) {
        const PatchSurface &room = mesh.surfaces[static_cast<std::size_t>(left_out)];
        bool others_block = true;
        for (std::uint32_t k = 0; k < mesh.patches.size(); ++k)
            if (!of_surface(mesh, k, left_out) && !geometry.blocks[k]) others_block = false;
        if (others_block) lumped = {room.first_patch, room.first_patch + room.patch_count};
    }
    const RowDistribution *distribution = options.distribution;
    // A distributed run either keeps each process's rows where they were computed, or collects
    // them and assembles F, after the exchange, on one process.
    const bool keep = distribution && distribution->keeps_rows();
    const bool symmetric = options.method == Method::adaptive;
    if (symmetric && rows_to_do < n) throw std::logic_error("compute_rows: adaptive's rows cannot be left out");
    auto mine = [&](std::size_t i) { return !of_surface(mesh, i, left_out) && (!distribution || distribution->mine(i)); };
    FormFactors F;
    F.n_ = n;
    F.errors = options.method == Method::adaptive || options.method == Method::hemisphere ? Errors::estimate : Errors::standard;
    std::size_t held = n;
    if (keep) {
        F.local_row_.assign(n, FormFactors::kNotHeld);
        held = 0;
        for (std::size_t i = 0; i < n; ++i)
            if (distribution->mine(i)) F.local_row_[i] = static_cast<std::uint32_t>(held++);
    }
    const bool dense = storage_for(n, options) == Storage::dense;
    if (dense) {
        check_allocation(2 * held * n * sizeof(double), memory_budget(options.max_memory),
                         "dense storage of F and its errors for " + std::to_string(n) + " patches" +
                             (keep ? " (" + std::to_string(held) + " rows on this process)" : std::string()),
                         "use --storage sparse (or raise --max-memory)");
        F.dense_F_.setZero(static_cast<Eigen::Index>(held), static_cast<Eigen::Index>(n));
        F.dense_E_.setZero(static_cast<Eigen::Index>(held), static_cast<Eigen::Index>(n));
    }
    // adaptive's rows kept on the processes send their mirrored entries to the rows' processes
    // after the rows: they are collected first.
    const bool collect = !dense || (distribution && !keep) || (keep && symmetric);
    std::vector<std::vector<RowEntry>> rows(collect ? n : 0);
    std::size_t my_work = 0;
    for (std::size_t i = 0; i < n; ++i)
        if (mine(i)) my_work += symmetric ? n - i : 1;
    // A symmetric row i holds the pairs (i, j ≥ i): progress counts pairs, so that the early
    // (longer) rows do not make the estimate of the time left run short.
    const std::string label = std::string("form factors (") + method_name(options.method) + (symmetric ? ", pairs i <= j)" : ", rows)");
    Progress progress(label, my_work, options.progress && !distribution);
    if (distribution) distribution->begin_progress(label, my_work, options.progress);
    std::vector<std::uint8_t> done(n, 0);
    // adaptive rows hold j > i and the mirrored entry: slot (j, i) is this row's alone.
    auto put_dense = [&](std::size_t i, const std::vector<RowEntry> &row) {
        const Eigen::Index r = F.dense_row(i);
        for (const RowEntry &e : row) {
            F.dense_F_(r, e.j) = e.F;
            F.dense_E_(r, e.j) = e.E;
            if (symmetric && !keep) {
                F.dense_F_(e.j, static_cast<Eigen::Index>(i)) = e.F_T;
                F.dense_E_(e.j, static_cast<Eigen::Index>(i)) = e.E_T;
            }
        }
    };
    auto work = [&](std::size_t i) {
        if (!mine(i)) return;
        std::vector<RowEntry> row;
        try {
            check_interrupt();
            row = compute_row(mesh, geometry, static_cast<std::uint32_t>(i), visibility, options, lumped);
        } catch (const Interrupted &) {
            if (!options.keep_partial) throw;
            return;  // this row stays empty; the run ends as soon as every task sees the flag
        }
        // What every method promises of a row (estimators.h): entries in strictly increasing j,
        // inside the matrix, finite. A row that breaks it is a bug, never bad input.
        for (std::size_t k = 0; k < row.size(); ++k) {
            CHECK_LT(row[k].j, n);
            if (k > 0) CHECK_LT(row[k - 1].j, row[k].j);
            LAMBERT_CHECK(std::isfinite(row[k].F) && std::isfinite(row[k].E) && std::isfinite(row[k].F_T) && std::isfinite(row[k].E_T));
        }
        done[i] = 1;
        if (!collect) put_dense(i, row);
        else rows[i] = std::move(row);
        progress.advance(symmetric ? n - i : 1);
        if (distribution) distribution->advance_progress(symmetric ? n - i : 1);
    };
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    if (!distribution) {
        arena.execute([&] { tbb::parallel_for(std::size_t{0}, n, work); });
    } else {
        // Every process reaches the exchange, a failed one with its error, so that none waits for
        // rows that will not come (a signal is every process's: they all stop).
        std::string failure;
        try {
            arena.execute([&] { tbb::parallel_for(std::size_t{0}, n, work); });
        } catch (const Interrupted &) {
            throw;
        } catch (const std::exception &e) {
            failure = e.what();
        }
        distribution->end_progress();
        if (keep) {
            distribution->agree(failure);
            if (symmetric) {
                // Each row j gets (j, i) for every i < j with an entry (i, j), from the process
                // of row i, in increasing i, before its own entries (all > j): as one process does.
                std::vector<RowDistribution::Routed> mirrored;
                for (std::size_t i = 0; i < n; ++i)
                    for (const RowEntry &e : rows[i]) mirrored.push_back({e.j, static_cast<std::uint32_t>(i), e.F_T, e.E_T});
                mirrored = distribution->route(std::move(mirrored));
                std::sort(mirrored.begin(), mirrored.end(), [](const auto &a, const auto &b) {
                    return a.row != b.row ? a.row < b.row : a.column < b.column;
                });
                std::vector<std::vector<RowEntry>> lower(n);
                for (const RowDistribution::Routed &e : mirrored) lower[e.row].push_back({e.column, e.F, e.E});
                std::vector<RowDistribution::Routed>().swap(mirrored);
                for (std::size_t i = 0; i < n; ++i) {
                    lower[i].insert(lower[i].end(), rows[i].begin(), rows[i].end());
                    rows[i] = std::move(lower[i]);
                    std::vector<RowEntry>().swap(lower[i]);
                }
            }
        } else if (!distribution->gather(rows, done, failure)) {
            F.assembled = false;
            return F;
        }
        if (collect && dense)
            for (std::size_t i = 0; i < n; ++i) {
                put_dense(i, rows[i]);
                std::vector<RowEntry>().swap(rows[i]);
            }
    }
    progress.finish();
    if (options.keep_partial && interrupt_requested()) {
        F.partial = true;
        // A symmetric row i is complete when every row up to i is: entry (i, k < i) came from row k.
        bool all_before = true;
        for (std::size_t i = 0; i < n; ++i) {
            if (done[i] && (!symmetric || all_before)) F.rows_done.push_back(static_cast<std::uint32_t>(i));
            all_before = all_before && done[i];
        }
    }
    if (!dense && symmetric && !keep) {
        // Mirror the upper rows: row j gets (j, i) for every i < j with an entry (i, j), in
        // increasing i, before its own entries (all > j).
        std::vector<std::vector<RowEntry>> lower(n);
        for (std::size_t i = 0; i < n; ++i)
            for (const RowEntry &e : rows[i]) lower[e.j].push_back({static_cast<std::uint32_t>(i), e.F_T, e.E_T});
        for (std::size_t i = 0; i < n; ++i) {
            lower[i].insert(lower[i].end(), rows[i].begin(), rows[i].end());
            rows[i] = std::move(lower[i]);
            std::vector<RowEntry>().swap(lower[i]);
        }
    }
    if (F.partial && symmetric) {
        // The mirrored entries of incomplete rows go too: a row is there whole or not at all.
        std::vector<std::uint8_t> complete(n, 0);
        for (std::uint32_t i : F.rows_done) complete[i] = 1;
        for (std::size_t i = 0; i < n; ++i) {
            if (complete[i]) continue;
            if (dense) {
                F.dense_F_.row(static_cast<Eigen::Index>(i)).setZero();
                F.dense_E_.row(static_cast<Eigen::Index>(i)).setZero();
            } else {
                rows[i].clear();
            }
        }
    }
    if (!dense) {
        std::size_t nnz = 0;
        for (const auto &row : rows) nnz += row.size();
        for (Eigen::SparseMatrix<double, Eigen::RowMajor> *M : {&F.sparse_F_, &F.sparse_E_}) {
            M->resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
            M->reserve(static_cast<Eigen::Index>(nnz));
        }
        for (std::size_t i = 0; i < n; ++i) {
            F.sparse_F_.startVec(static_cast<Eigen::Index>(i));
            F.sparse_E_.startVec(static_cast<Eigen::Index>(i));
            for (const RowEntry &e : rows[i]) {
                F.sparse_F_.insertBack(static_cast<Eigen::Index>(i), e.j) = e.F;
                F.sparse_E_.insertBack(static_cast<Eigen::Index>(i), e.j) = e.E;
            }
        }
        F.sparse_F_.finalize();
        F.sparse_E_.finalize();
    }
    return F;
}

}  // namespace

FormFactors compute(const PatchMesh &mesh, const Visibility &visibility, const Options &options) {
    return compute_rows(mesh, PatchGeometry(mesh), visibility, options, -1);
}

SurfaceRun compute_surfaces(const PatchMesh &mesh, const Visibility &visibility, const Options &options, bool every_row) {
    const PatchGeometry geometry(mesh);
    SurfaceRun run;
    if (!every_row && options.method != Method::adaptive) {
        const Enclosure e = enclosure_surface(mesh, geometry);
        run.enclosure = e.surface, run.enclosure_row_sum = e.row_sum;
    }
    run.F = compute_rows(mesh, geometry, visibility, options, run.enclosure);
    // A distributed run's process holds only its rows: the caller sums them where they are (SurfaceSums).
    if (!run.F.partial && run.F.holds_every_row()) run.S = aggregate_surfaces(run.F, mesh, run.enclosure, run.enclosure_row_sum);
    return run;
}

Diagnostics diagnose(const FormFactors &F, const PatchMesh &mesh, int left_out) {
    LAMBERT_CHECK(F.holds_every_row());  // the whole matrix, not a distributed process's rows
    std::vector<RowDiagnostics> rows;
    for (std::size_t i = 0; i < F.size(); ++i)
        if (!of_surface(mesh, i, left_out)) rows.push_back(diagnose_row(F, mesh, i, left_out, [&](std::size_t j) { return F.value(j, i); }));
    return combine(rows);
}

Diagnostics combine(const std::vector<RowDiagnostics> &rows) {
    Diagnostics d;
    d.row_sum_min = rows.empty() ? 0 : 1e300;
    double sum_of_sums = 0, sum_rel = 0;
    for (const RowDiagnostics &r : rows) {
        d.row_sum_min = std::min(d.row_sum_min, r.sum);
        d.row_sum_max = std::max(d.row_sum_max, r.sum);
        sum_of_sums += r.sum;
        sum_rel += r.relative_sum;
        d.reciprocity_max = std::max(d.reciprocity_max, r.relative_max);
        d.reciprocity_absolute_max = std::max(d.reciprocity_absolute_max, r.absolute_max);
        d.pairs_checked += r.pairs_checked;
        d.pairs_one_sided += r.pairs_one_sided;
    }
    d.row_sum_mean = rows.empty() ? 0 : sum_of_sums / static_cast<double>(rows.size());
    d.reciprocity_mean = d.pairs_checked ? sum_rel / static_cast<double>(d.pairs_checked) : 0;
    return d;
}

namespace {
// Symmetrised exchange G_ij = (A_i F_ij + A_j F_ji)/2 with its error, applied back to F.
void symmetrise(FormFactors &F, const PatchMesh &mesh) {
    if (F.storage() == Storage::dense) {
        const auto n = static_cast<Eigen::Index>(F.size());
        Eigen::VectorXd A(n);
        for (Eigen::Index i = 0; i < n; ++i) A(i) = mesh.patches[i].area;
        const Eigen::MatrixXd G = A.asDiagonal() * F.dense_F_;
        const Eigen::MatrixXd EG = A.asDiagonal() * F.dense_E_;
        F.dense_F_ = A.cwiseInverse().asDiagonal() * (0.5 * (G + G.transpose()));
        if (F.errors == Errors::estimate) F.dense_E_ = A.cwiseInverse().asDiagonal() * (0.5 * (EG + EG.transpose()));
        else F.dense_E_ = A.cwiseInverse().asDiagonal() * (0.5 * (EG.cwiseAbs2() + EG.transpose().cwiseAbs2()).cwiseSqrt());
        return;
    }
    const FormFactors original = F;
    F.transform([&](std::size_t i, std::size_t j, double Fij, double Eij) {
        const double Ai = mesh.patches[i].area, Aj = mesh.patches[j].area;
        const double G = 0.5 * (Ai * Fij + Aj * original.value(j, i));
        const double a = Ai * Eij, b = Aj * original.std_error(j, i);
        const double EG = 0.5 * (F.errors == Errors::estimate ? a + b : std::hypot(a, b));
        return std::pair{G / Ai, EG / Ai};
    });
}
}  // namespace

std::vector<RowDistribution::Routed> transposed_rows(const FormFactors &F, const RowDistribution &rows, std::size_t lo, std::size_t hi) {
    using Routed = RowDistribution::Routed;
    std::vector<Routed> out;
    for (std::size_t i = 0; i < F.size(); ++i)
        F.for_each_in_row(i, [&](std::size_t j, double f, double e) {
            if (j >= lo && j < hi) out.push_back({static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(i), f, e});
        });
    std::vector<Routed> transposed = rows.route(std::move(out));
    std::sort(transposed.begin(), transposed.end(), [](const Routed &a, const Routed &b) {
        return a.row != b.row ? a.row < b.row : a.column < b.column;
    });
    return transposed;
}

namespace {
/// symmetrise() on the rows this process holds, from their entries and their transposes (which
/// the other processes send), with one process's arithmetic for each storage: dense rows get
/// every entry as (1/A_i)(½(A_i F_ij + A_j F_ji)), as its matrix expression computes them;
/// sparse rows first gain the entries only their transpose has, then get ½(A_i F_ij + A_j F_ji)/A_i.
void symmetrise_kept(FormFactors &F, const PatchMesh &mesh, const RowDistribution &rows) {
    const std::vector<RowDistribution::Routed> transposed = transposed_rows(F, rows, 0, F.size());
    const bool linear = F.errors == Errors::estimate;
    const std::size_t n = F.size();
    std::size_t at = 0;  // transposed[at]: the first of row i's
    if (F.storage() == Storage::dense) {
        std::vector<double> tF(n), tE(n);
        for (std::size_t i = 0; i < n; ++i) {
            if (!F.holds(i)) continue;
            std::fill(tF.begin(), tF.end(), 0.0), std::fill(tE.begin(), tE.end(), 0.0);
            for (; at < transposed.size() && transposed[at].row == i; ++at) {
                tF[transposed[at].column] = transposed[at].F;
                tE[transposed[at].column] = transposed[at].E;
            }
            const Eigen::Index r = F.dense_row(i);
            const double Ai = mesh.patches[i].area, inverse = 1.0 / Ai;
            for (std::size_t j = 0; j < n; ++j) {
                const double Aj = mesh.patches[j].area;
                const double a = Ai * F.dense_E_(r, j), b = Aj * tE[j];
                F.dense_F_(r, j) = inverse * (0.5 * (Ai * F.dense_F_(r, j) + Aj * tF[j]));
                F.dense_E_(r, j) = inverse * (0.5 * (linear ? a + b : std::sqrt(a * a + b * b)));
            }
        }
        return;
    }
    using Triplet = Eigen::Triplet<double>;
    std::vector<Triplet> values, errors;
    for (std::size_t i = 0; i < n; ++i) {
        const double Ai = mesh.patches[i].area;
        auto put = [&](std::size_t j, double fij, double eij, double fji, double eji) {
            const double Aj = mesh.patches[j].area;
            const double G = 0.5 * (Ai * fij + Aj * fji);
            const double a = Ai * eij, b = Aj * eji;
            const double EG = 0.5 * (linear ? a + b : std::hypot(a, b));
            values.emplace_back(Eigen::Index(i), Eigen::Index(j), G / Ai);
            errors.emplace_back(Eigen::Index(i), Eigen::Index(j), EG / Ai);
        };
        // Row i's stored entries and its transposes', merged in increasing column.
        std::size_t end = at, t = at;
        while (end < transposed.size() && transposed[end].row == i) ++end;
        F.for_each_in_row(i, [&](std::size_t j, double f, double e) {
            for (; t < end && transposed[t].column < j; ++t) put(transposed[t].column, 0.0, 0.0, transposed[t].F, transposed[t].E);
            if (t < end && transposed[t].column == j) put(j, f, e, transposed[t].F, transposed[t].E), ++t;
            else put(j, f, e, 0.0, 0.0);
        });
        for (; t < end; ++t) put(transposed[t].column, 0.0, 0.0, transposed[t].F, transposed[t].E);
        at = end;
    }
    const auto size = static_cast<Eigen::Index>(n);
    F.sparse_F_ = Eigen::SparseMatrix<double, Eigen::RowMajor>(size, size);
    F.sparse_E_ = Eigen::SparseMatrix<double, Eigen::RowMajor>(size, size);
    F.sparse_F_.setFromTriplets(values.begin(), values.end());
    F.sparse_E_.setFromTriplets(errors.begin(), errors.end());
}
}  // namespace

void average_reciprocity(FormFactors &F, const PatchMesh &mesh, const RowDistribution *rows) {
    if (!F.holds_every_row()) {
        LAMBERT_CHECK(rows != nullptr && rows->keeps_rows());  // a distributed process's rows: the others' transposes
        symmetrise_kept(F, mesh, *rows);
        return;
    }
    // Entries seen from one side only (F_ij stored, F_ji not) must exist on both sides first.
    if (F.storage() == Storage::sparse) {
        Eigen::SparseMatrix<double, Eigen::RowMajor> pattern = F.sparse_F_;
        for (std::size_t k = 0; k < static_cast<std::size_t>(pattern.nonZeros()); ++k) pattern.valuePtr()[k] = 1;
        Eigen::SparseMatrix<double, Eigen::RowMajor> both = pattern + Eigen::SparseMatrix<double, Eigen::RowMajor>(pattern.transpose());
        for (std::size_t k = 0; k < static_cast<std::size_t>(both.nonZeros()); ++k) both.valuePtr()[k] = 0;
        F.sparse_F_ = both + F.sparse_F_;
        F.sparse_E_ = both + F.sparse_E_;
    }
    symmetrise(F, mesh);
}

int scale_closure(FormFactors &F, const PatchMesh &mesh, double tolerance, const RowDistribution *rows) {
    average_reciprocity(F, mesh, rows);
    const bool kept = !F.holds_every_row();
    const std::size_t n = F.size();
    // G = A F is symmetric now. Find d > 0 with Σ_j d_i G_ij d_j = A_i (rows of F sum to 1):
    // the symmetric Sinkhorn–Knopp iteration d_i ← √(d_i A_i / Σ_j G_ij d_j). With the rows
    // kept on several processes each iterates its rows' d_i; they share d after every step.
    std::vector<double> d(n, 1.0), s(n);
    int iteration = 0;
    for (; iteration < 10000; ++iteration) {
        double worst = 0;
        std::size_t empty = n;  // the first row that sees nothing
        for (std::size_t i = 0; i < n && empty == n; ++i) {
            if (!F.holds(i)) continue;
            double sum = 0;
            F.for_each_in_row(i, [&](std::size_t j, double Fij, double) { sum += mesh.patches[i].area * Fij * d[j]; });
            if (sum <= 0) empty = i;
            s[i] = sum;
            worst = std::max(worst, std::abs(d[i] * sum / mesh.patches[i].area - 1));
        }
        if (kept) empty = static_cast<std::size_t>(-rows->largest(-static_cast<double>(empty)));
        if (empty < n) throw InputError("--closure scale", "patch " + std::to_string(empty) + " sees nothing (a closed enclosure is expected)");
        if (kept) worst = rows->largest(worst);
        if (worst < tolerance) break;
        for (std::size_t i = 0; i < n; ++i)
            if (F.holds(i)) d[i] = std::sqrt(d[i] * mesh.patches[i].area / s[i]);
        if (kept) rows->share_rows(d);
    }
    F.transform([&](std::size_t i, std::size_t j, double Fij, double Eij) { return std::pair{d[i] * d[j] * Fij, d[i] * d[j] * Eij}; });
    return iteration;
}

SurfaceMatrix aggregate_surfaces(const FormFactors &F, const PatchMesh &mesh, int enclosure, double enclosure_row_sum) {
    LAMBERT_CHECK(F.holds_every_row());  // the whole matrix, not a distributed process's rows
    SurfaceSums sums(mesh, F.errors);
    for (std::size_t i = 0; i < F.size(); ++i) sums.add(i, sums.row_part(F, i));
    return std::move(sums).finish(enclosure, enclosure_row_sum);
}

SurfaceSums::SurfaceSums(const PatchMesh &mesh, Errors errors)
    : mesh_(mesh), linear_(errors == Errors::estimate), index_(mesh.surfaces.size(), -1) {
    for (std::size_t s = 0; s < mesh.surfaces.size(); ++s) {
        if (mesh.surfaces[s].obstruction_only) continue;
        index_[s] = static_cast<int>(S_.names.size());
        S_.names.push_back(mesh.surfaces[s].name);
        S_.areas.push_back(mesh.surfaces[s].area);
    }
    const auto m = static_cast<Eigen::Index>(S_.names.size());
    S_.F.setZero(m, m);
    var_.setZero(m, m);  // Σ of (A_i E_ij)², or of A_i E_ij (Errors::estimate)
}

std::vector<SurfaceSums::Part> SurfaceSums::row_part(const FormFactors &F, std::size_t i) const {
    std::vector<Part> parts;
    const double Ai = mesh_.patches[i].area;
    int last = -1;
    F.for_each_in_row(i, [&](std::size_t j, double Fij, double Eij) {
        const int H = index_[mesh_.patches[j].surface];
        // A surface's patches are consecutive, so its entries are too: a new part at each change.
        if (H != last) parts.push_back({static_cast<std::uint32_t>(H), 0, 0}), last = H;
        parts.back().F += Ai * Fij;
        parts.back().E += linear_ ? Ai * Eij : (Ai * Eij) * (Ai * Eij);
    });
    return parts;
}

void SurfaceSums::add(std::size_t i, const std::vector<Part> &parts) {
    const int G = index_[mesh_.patches[i].surface];
    for (const Part &p : parts) {
        S_.F(G, p.surface) += p.F;
        var_(G, p.surface) += p.E;
    }
}

SurfaceMatrix SurfaceSums::finish(int enclosure, double enclosure_row_sum) && {
    SurfaceMatrix S = std::move(S_);
    const auto m = static_cast<Eigen::Index>(S.names.size());
    S.E = linear_ ? var_ : Eigen::MatrixXd(var_.cwiseSqrt());
    for (Eigen::Index G = 0; G < m; ++G) {
        S.F.row(G) /= S.areas[G];
        S.E.row(G) /= S.areas[G];
    }
    if (enclosure >= 0) {
        // Its rows sum to enclosure_row_sum (every ray from it meets the front of a patch, but
        // from where solids rest on it), and A_G F_GH = A_H F_HG.
        const int G = index_[static_cast<std::size_t>(enclosure)];
        double others = 0, others_error = 0;
        for (Eigen::Index H = 0; H < m; ++H) {
            if (H == G) continue;
            const double ratio = S.areas[H] / S.areas[G];
            S.F(G, H) = ratio * S.F(H, G);
            S.E(G, H) = ratio * S.E(H, G);
            others += S.F(G, H);
            others_error += linear_ ? S.E(G, H) : S.E(G, H) * S.E(G, H);
        }
        S.F(G, G) = std::max(0.0, enclosure_row_sum - others);
        S.E(G, G) = linear_ ? others_error : std::sqrt(others_error);
    }
    return S;
}

}  // namespace lambert::formfactor
