// Form factors between the patches of a PatchMesh.
//
//   F_ij = 1/A_i ∫_{A_i} ∫_{A_j} V(x, y) cosθ_x cosθ_y / (π r²) dA_y dA_x
//
// F_ij is the fraction of the energy leaving patch i (Lambertian, one-sided) that arrives at
// patch j, blocked by any patch between them (visibility V by shadow rays).
// Invariants the tests check:  A_i F_ij = A_j F_ji;  Σ_j F_ij ≤ 1, = 1 in a closed enclosure.
// Determinism: pair (i, j) draws only from Rng(seed, hash(i, j)), a shooting patch i only from
// Rng(seed, hash(i)); rows are computed independently and written to their own slots, so the
// matrix is the same bit for bit for any thread count.
// Matrix rows and columns are the radiating patches 0 … #R−1 (obstruction-only patches, which
// come after them, only block).
#pragma once

#include "core/output_file.h"
#include "core/ray_scene.h"
#include "meshing/patch_mesh.h"

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace lambert::formfactor {

enum class Method {
    hybrid,  // Gauss points on A_i × exact point-to-polygon factor, × visible fraction by shadow rays
    pairs,   // the lecture's estimator: N stratified point pairs, kernel A_j cos cos/(π r²) V
    rays,    // N stratified cosine-weighted rays per patch, each credited to the patch it hits
    adaptive,  // exact visible part of A_j from each quadrature point (occluders in the shaft clipped out), adaptive outer integral
    hemisphere,  // whole rows: exact hidden-surface removal from each quadrature point of A_i, adaptive outer integral over A_i
};
const char *method_name(Method m);
std::optional<Method> parse_method(const std::string &name);

enum class Storage { automatic, dense, sparse };

struct RowEntry;  // one entry of a computed row (estimators.h)

/// How a run on several processes (MPI ranks: cli/distributed.cpp) shares the rows of F: which
/// rows this process computes, and the exchange that brings every process's rows to the one that
/// assembles F. Each row is computed by one process exactly as it would be alone (its random
/// numbers are seeded by the pair), and the assembling process builds F from the rows as compute()
/// does, so the matrix is the same bits for any number of processes.
class RowDistribution {
  public:
    virtual ~RowDistribution() = default;
    /// Whether this process computes row i.
    virtual bool mine(std::size_t row) const = 0;
    /// Called by every process when its rows are done (`failure`: the error that stopped them,
    /// empty if none). Throws, on every process, the first process's error if any failed; else
    /// moves the other processes' rows (and `done` flags) into the assembling process's, and
    /// returns whether this process is the one that assembles F.
    virtual bool gather(std::vector<std::vector<RowEntry>> &rows, std::vector<std::uint8_t> &done, const std::string &failure) const = 0;
    /// Whether each process keeps the rows it computed (a solve on the distributed rows,
    /// radiosity::Exchange) instead of gathering them: compute() then calls agree(), not gather(),
    /// and returns on every process a FormFactors that holds its own rows (FormFactors::holds).
    virtual bool keeps_rows() const { return false; }
    /// Throws, on every process, the first failed process's error (`failure` as for gather()).
    virtual void agree(const std::string &failure) const = 0;
    /// An entry on its way to the process that holds its row.
    struct Routed {
        std::uint32_t row, column;
        double F, E;
    };
    /// With rows kept: sends each entry to the process whose row it is; returns, on every
    /// process, what it received, in no particular order. (adaptive's row i gives the entries
    /// (j, i) of the rows j > i; the transposes for the diagnostics.)
    virtual std::vector<Routed> route(std::vector<Routed> entries) const = 0;
    /// With rows kept: `per_row[i]` is set where row i is held; fills in, on every process, the
    /// values of the rows the others hold (the corrections' scale factors).
    virtual void share_rows(std::span<double> per_row) const = 0;
    /// The largest of every process's `x`, on every one.
    virtual double largest(double x) const = 0;
    /// The rows' progress, shown for every process by one of them (compute()'s own line is then
    /// off): begin_progress on every process before its rows, with its share of the work;
    /// advance_progress from any thread as rows finish; end_progress when this process's rows
    /// are done (the one that shows them keeps its line going until every process has ended).
    virtual void begin_progress(const std::string &label, std::uint64_t work_here, bool enabled) const = 0;
    virtual void advance_progress(std::uint64_t work) const = 0;
    virtual void end_progress() const = 0;
};

/// An estimate of the relative cost of each row of `method` (for dealing rows to processes): the
/// share of the patches in front of patch i (the rest are culled), from a fixed sample of them;
/// for adaptive, whose row i holds the pairs j ≥ i, times the patches from i on.
std::vector<double> row_costs(const PatchMesh &mesh, Method method);
/// Deals the rows to `processes` processes: contiguous blocks of about equal estimated cost, 16
/// per process, dealt round-robin; owner[i] for each row. Deterministic.
std::vector<std::uint32_t> deal_rows(const std::vector<double> &costs, std::uint32_t processes);

struct Options {
    Method method = Method::hybrid;
    int samples = 0;            // 0: the method's default (hybrid 16 shadow rays per Gauss point, at most 16 points' worth; pairs 256; rays 4096)
    std::uint64_t seed = 0;
    int threads = 0;            // 0: all cores
    Storage storage = Storage::automatic;
    std::size_t max_memory = 0;  // bytes; 0: 80 % of the available memory
    bool progress = true;
    bool keep_partial = false;  // on a signal, return the rows done (FormFactors::rows_done) instead of throwing Interrupted
    double tolerance = 0;       // 0: the method's default (default_tolerance). adaptive: relative error target of each
                                // entry; hemisphere: absolute target of each entry's error estimate
    const RowDistribution *distribution = nullptr;  // a run on several processes: this one's rows (keep_partial unsupported)
};
/// The method when none is named: `hemisphere` (exact visibility) for what a heat-transfer user
/// asks for, a surface matrix or a View3D file (`scene_source` ends in .vs3), where `hybrid`'s
/// sampled shadows leave a surface entry a few percent off (the obstructed squares: 0.1544
/// ± 0.0055 against 0.1498687); `hybrid` otherwise. The CLI and the Python module both ask here.
Method default_method(bool surface_matrix, const std::string &scene_source);
int default_samples(Method m);
double default_tolerance(Method m);  // adaptive 1e-5, hemisphere 3e-4, 0 for the others
/// options.tolerance, or the method's default when it is 0.
double tolerance_of(const Options &options);

/// One F_ij estimate and its standard error (both dimensionless).
struct Estimate {
    double value = 0;
    double std_error = 0;
};

/// What --debug-pair prints: how one entry was computed.
struct PairDebug {
    int quadrature_order = 0;      // hybrid: Gauss points per axis on A_i
    int samples = 0;               // point pairs (pairs) or shadow rays (hybrid) used
    int blocked = 0;               // shadow rays that were blocked
    double unoccluded = 0;         // hybrid: Σ_k w_k F(x_k → j), the factor without visibility
    double kernel_mean = 0, kernel_std = 0;  // pairs: the kernel samples' mean and standard deviation
    bool culled = false;           // one patch is entirely behind the other's plane
    bool umbra = false;            // adaptive: the blockers' umbrae hide all of the receiver from all of the outer patch
    int occluders = 0;             // adaptive: patches reaching into the pair's shaft
    int regions = 0;               // adaptive: sub-regions of the outer patch the integral ended with; hemisphere: the row's views'
    int refined = 0;               // hemisphere: entries of the row refined alone after the views
    std::string how;               // hemisphere: how the entry was computed
    bool outer_is_j = false;       // adaptive: the outer integral ran over A_j (the smaller patch)
};

/// F_ij by `pairs`, `hybrid` or `adaptive` (for `rays` and `hemisphere`, the entry of row i,
/// computed whole). Seeds its own Rng(options.seed, hash(i, j)); `adaptive` and `hemisphere` draw
/// no random numbers.
Estimate estimate_pair(const PatchMesh &mesh, std::uint32_t i, std::uint32_t j, const Visibility &visibility,
                       const Options &options, PairDebug *debug = nullptr);

/// What a FormFactors' E holds: standard errors of independent random estimates (`pairs`,
/// `hybrid`, `rays`), which add in quadrature, or quadrature error estimates (`adaptive`,
/// `hemisphere`), which are not random and add as they are: a sum's error is at most the sum of
/// its terms' errors, and the entries of a row can all be off the same way.
enum class Errors { standard, estimate };

/// The #R by #R matrix F and its standard errors E (same storage).
class FormFactors {
  public:
    std::size_t size() const { return n_; }
    Errors errors = Errors::standard;
    /// After an interrupted compute() with keep_partial: the rows computed (the others are empty).
    std::vector<std::uint32_t> rows_done;
    bool partial = false;
    /// false on a process of a distributed run that only computed rows (Options::distribution):
    /// the matrix is on the assembling process.
    bool assembled = true;
    Storage storage() const { return dense_F_.cols() > 0 ? Storage::dense : Storage::sparse; }
    /// Whether this process holds row i: every row, but on a process of a distributed run whose
    /// processes keep their rows (RowDistribution::keeps_rows), only its own (the others are empty).
    bool holds(std::size_t i) const { return local_row_.empty() || local_row_[i] != kNotHeld; }
    bool holds_every_row() const { return assembled && local_row_.empty(); }
    /// Where row i is in the dense storage (held rows only).
    Eigen::Index dense_row(std::size_t i) const {
        return static_cast<Eigen::Index>(local_row_.empty() ? i : local_row_[i]);
    }
    double value(std::size_t i, std::size_t j) const;
    double std_error(std::size_t i, std::size_t j) const;
    /// Calls f(j, F_ij, E_ij) for the stored entries of row i, in increasing j (none for a row not held).
    template <class Fn>
    void for_each_in_row(std::size_t i, Fn &&f) const {
        if (storage() == Storage::dense) {
            if (!holds(i)) return;
            const Eigen::Index r = dense_row(i);
            for (std::size_t j = 0; j < n_; ++j)
                if (dense_F_(r, j) != 0 || dense_E_(r, j) != 0) f(j, dense_F_(r, j), dense_E_(r, j));
        } else {
            for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(sparse_F_, i), e(sparse_E_, i); it; ++it, ++e)
                f(static_cast<std::size_t>(it.col()), it.value(), e.value());
        }
    }
    std::size_t nonzeros() const;
    /// Row i's sum Σ_j F_ij and its errors' Σ_j E_ij, in increasing j (0 for a row not held).
    std::pair<double, double> row_sum(std::size_t i) const {
        double sum = 0, error = 0;
        for_each_in_row(i, [&](std::size_t, double f, double e) { sum += f, error += e; });
        return {sum, error};
    }
    /// Applies g(i, j, F, E) → (F', E') to every stored entry.
    template <class Fn>
    void transform(Fn &&g) {
        if (storage() == Storage::dense) {
            for (std::size_t i = 0; i < n_; ++i) {
                if (!holds(i)) continue;
                const Eigen::Index r = dense_row(i);
                for (std::size_t j = 0; j < n_; ++j)
                    if (dense_F_(r, j) != 0 || dense_E_(r, j) != 0) {
                        const auto [f, e] = g(i, j, dense_F_(r, j), dense_E_(r, j));
                        dense_F_(r, j) = f;
                        dense_E_(r, j) = e;
                    }
            }
        } else {
            for (std::size_t i = 0; i < n_; ++i)
                for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(sparse_F_, i), e(sparse_E_, i); it; ++it, ++e) {
                    const auto [f, err] = g(i, static_cast<std::size_t>(it.col()), it.value(), e.value());
                    it.valueRef() = f;
                    e.valueRef() = err;
                }
        }
    }

    /// Dense storage: a row per held row (all n, or this process's block: local_row_), n columns.
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> dense_F_, dense_E_;
    Eigen::SparseMatrix<double, Eigen::RowMajor> sparse_F_, sparse_E_;  // n by n (rows not held empty)
    std::size_t n_ = 0;
    static constexpr std::uint32_t kNotHeld = UINT32_MAX;
    /// Empty where every row is held; else, per row, its row in the dense storage or kNotHeld.
    std::vector<std::uint32_t> local_row_;
};

/// The storage compute() uses: options.storage, or for Storage::automatic dense where F and E
/// for all n patches take at most half of the memory budget (sparse otherwise). It depends on n,
/// not on how many processes share the rows, so that F B sums in the same order for any.
Storage storage_for(std::size_t n, const Options &options);

/// The whole matrix. Throws ResourceError (naming --storage sparse / --max-memory) when dense
/// storage was asked for and does not fit.
FormFactors compute(const PatchMesh &mesh, const Visibility &visibility, const Options &options);

/// Reciprocity and closure as computed, before any correction.
struct Diagnostics {
    // |A_i F_ij − A_j F_ji| / max(A_i F_ij, A_j F_ji), over the pairs_checked pairs whose two
    // entries are both non-zero (for a pair that only one side sees it would be 1, however
    // small the entry: those are in the absolute figure alone).
    double reciprocity_max = 0, reciprocity_mean = 0;
    // max |A_i F_ij − A_j F_ji| / max(A_i, A_j) over every pair with either entry non-zero: in the
    // units of an entry, at most twice the larger of the two entries' absolute errors.
    double reciprocity_absolute_max = 0;
    double row_sum_min = 0, row_sum_max = 0, row_sum_mean = 0;
    std::size_t pairs_checked = 0, pairs_one_sided = 0;
};
/// Rows of the patches of surface `left_out` (an index into mesh.surfaces), and pairs with one
/// of them, are not counted (compute_surfaces leaves them out).
Diagnostics diagnose(const FormFactors &F, const PatchMesh &mesh, int left_out = -1);
/// One row's part of diagnose(), and its errors' sum: computed where the row is (a distributed
/// run's process that holds it), then combined in row order, so that the figures are the same
/// bits however the rows were shared.
struct RowDiagnostics {
    double sum = 0, error_sum = 0;
    double relative_sum = 0, relative_max = 0, absolute_max = 0;
    std::uint64_t pairs_checked = 0, pairs_one_sided = 0;
};
/// Row i (held by F); `transposed(j)` gives F_ji, 0 where it is not stored.
template <class Transposed>
RowDiagnostics diagnose_row(const FormFactors &F, const PatchMesh &mesh, std::size_t i, int left_out, Transposed &&transposed);
/// The figures of the rows counted, in row order.
Diagnostics combine(const std::vector<RowDiagnostics> &rows);

/// With rows kept (`rows` a distribution that keeps them): the transposes of this process's rows j
/// in [lo, hi), as (row j, column i, F_ij, E_ij) from the processes that hold rows i (route),
/// sorted by row, then column.
std::vector<RowDistribution::Routed> transposed_rows(const FormFactors &F, const RowDistribution &rows, std::size_t lo, std::size_t hi);

/// --reciprocity average: A_i F_ij and A_j F_ji both replaced by their mean. With `rows` (the
/// distribution of a run whose processes keep their rows), on every process of it, for the rows
/// it holds: each sends its entries to the process of their transposes' rows, and each entry
/// gets the same bits as one process computes.
void average_reciprocity(FormFactors &F, const PatchMesh &mesh, const RowDistribution *rows = nullptr);
/// --closure scale: for a closed enclosure, G = A F symmetrised, then scaled as D G D (D diagonal,
/// symmetric Sinkhorn iteration) so that every row of F sums to 1 and reciprocity holds.
/// Returns the number of iterations; throws InputError if a row has no entries. With `rows`, as
/// for average_reciprocity: each process iterates its rows' factors and they share D each step.
int scale_closure(FormFactors &F, const PatchMesh &mesh, double tolerance = 1e-12, const RowDistribution *rows = nullptr);

/// `--reciprocity average` (when `average`), then `--closure scale` (when `scale`): what was done,
/// as " reciprocity averaged; closure scaled (N iterations);". Where the row sums stray more
/// than 5 % from 1 before scaling, `warning` gets the sentence that asks whether the scene is a
/// closed enclosure (it is scaled anyway). `rows` as for average_reciprocity.
std::string correct(FormFactors &F, const PatchMesh &mesh, bool average, bool scale, std::string &warning,
                    const RowDistribution *rows = nullptr);

/// Surface-to-surface matrix over the radiating surfaces: F_GH = Σ_{i∈G, j∈H} A_i F_ij / A_G,
/// and its error: for standard errors (FormFactors::errors), assuming independent entries (an
/// upper bound for `rays`, whose entries in a row are negatively correlated); for error
/// estimates, the same sum over the entries' estimates.
struct SurfaceMatrix {
    std::vector<std::string> names;
    std::vector<double> areas;
    Eigen::MatrixXd F, E;  // #S by #S
};
/// With `enclosure` (an index into mesh.surfaces, whose patches' rows F does not hold; see
/// compute_surfaces), that surface G's entries come from the others' rows by reciprocity,
/// F_GH = A_H F_HG / A_G, and its own from closure, F_GG = enclosure_row_sum − Σ_{H≠G} F_GH
/// (its rows' area-weighted sum: 1 less what solids resting on it cover); their errors the same
/// way (E_GG: the E_GH summed as above).
SurfaceMatrix aggregate_surfaces(const FormFactors &F, const PatchMesh &mesh, int enclosure = -1, double enclosure_row_sum = 1);

/// aggregate_surfaces() a row at a time: each row's sums per surface it reaches (row_part, where
/// the row is: a distributed run's process that holds it), added in row order (add), then the
/// matrix (finish). aggregate_surfaces() does the same, so the bits do not depend on where the
/// rows were.
class SurfaceSums {
  public:
    /// Row i's Σ_{j∈H} A_i F_ij and its errors' (Σ A_i E_ij, or Σ (A_i E_ij)² for standard
    /// errors) for each surface index H it reaches, in the order of its first entry there.
    struct Part {
        std::uint32_t surface;
        double F, E;
    };
    SurfaceSums(const PatchMesh &mesh, Errors errors);
    std::vector<Part> row_part(const FormFactors &F, std::size_t i) const;
    /// Row i's parts, added in increasing i.
    void add(std::size_t i, const std::vector<Part> &parts);
    SurfaceMatrix finish(int enclosure = -1, double enclosure_row_sum = 1) &&;

  private:
    const PatchMesh &mesh_;
    bool linear_;
    std::vector<int> index_;  // mesh surface → matrix row (−1: obstruction only)
    SurfaceMatrix S_;
    Eigen::MatrixXd var_;
};

/// The surface matrix (lambert formfactor --surfaces): compute() and aggregate_surfaces(),
/// except where the scene has an enclosure (one surface, a closed convex room around everything
/// else, from which every ray meets the front of a patch but where solids rest on it:
/// enclosure_surface in estimators.h) and every_row is false. Then its patches' rows are not computed: their sum over the surface is
/// what reciprocity and closure give (aggregate_surfaces). Not for `adaptive`, whose rows each
/// give pairs both ways; it computes every row.
struct SurfaceRun {
    // The patch rows computed (the enclosure's are empty). With `hemisphere`, where every other
    // patch can block, a row may give the enclosure's patches as one entry, at its first patch
    // (hemisphere_row's `lumped`): F is then good for sums over the enclosure, not patch by patch.
    FormFactors F;
    int enclosure = -1;  // the surface whose rows were left out (index into mesh.surfaces), or −1
    double enclosure_row_sum = 1;  // Enclosure::row_sum
    SurfaceMatrix S;
};
SurfaceRun compute_surfaces(const PatchMesh &mesh, const Visibility &visibility, const Options &options, bool every_row = false);

/// A matrix given by the user (a Matrix Market file, a SciPy matrix) as FormFactors of the n
/// radiating patches, with errors 0: InputError naming `where` unless it is n × n, finite, without
/// negative entries, and every row sums to at most 1 + row_tolerance (a patch cannot send out
/// more than it emits; Monte Carlo rows may overshoot by their noise).
FormFactors from_matrix(Eigen::SparseMatrix<double, Eigen::RowMajor> F, std::size_t n, const std::string &where, double row_tolerance);

/// Matrix Market "coordinate real general", 1-based, 17 significant digits, written atomically.
void write_matrix_market(const std::filesystem::path &path, const FormFactors &F, bool std_errors,
                         const std::string &comment);
/// The same file, an entry at a time in row order (a distributed run streams its processes' rows
/// to the one that writes): a temporary file renamed by commit(), removed if it is never called.
class MatrixMarketWriter {
  public:
    MatrixMarketWriter(std::filesystem::path path, std::size_t n, std::size_t nonzeros, const std::string &comment);
    ~MatrixMarketWriter();
    MatrixMarketWriter(const MatrixMarketWriter &) = delete;
    MatrixMarketWriter &operator=(const MatrixMarketWriter &) = delete;
    void entry(std::size_t i, std::size_t j, double value);
    void commit();

  private:
    std::filesystem::path path_;
    std::unique_ptr<OutputFile> out_;
    std::FILE *file_ = nullptr;
    std::size_t expected_ = 0, written_ = 0;
};
/// Reads a Matrix Market coordinate real matrix (F.mtx); InputError naming the file and line.
/// With form_factors, a negative entry is an error too.
Eigen::SparseMatrix<double, Eigen::RowMajor> read_matrix_market(const std::filesystem::path &path, bool form_factors = false);
/// Surface matrix as CSV (names as header row and first column, and a last column `sky`: 1 − the
/// row's sum, what leaves the surface and meets none), areas as `name,area`, and, where
/// `errors_path` is not empty, the entries' errors as a CSV like the matrix's (its sky column:
/// the row's errors summed).
void write_surface_csv(const std::filesystem::path &matrix_path, const std::filesystem::path &areas_path,
                       const SurfaceMatrix &S, const std::filesystem::path &errors_path = {});

template <class Transposed>
RowDiagnostics diagnose_row(const FormFactors &F, const PatchMesh &mesh, std::size_t i, int left_out, Transposed &&transposed) {
    RowDiagnostics d;
    const double Ai = mesh.patches[i].area;
    auto of_left_out = [&](std::size_t k) { return left_out >= 0 && mesh.patches[k].surface == static_cast<std::uint32_t>(left_out); };
    F.for_each_in_row(i, [&](std::size_t j, double Fij, double Eij) {
        d.sum += Fij, d.error_sum += Eij;
        if (of_left_out(j)) return;
        // Each unordered pair once: from the lower row, or from the upper one when the lower row
        // has no entry for it.
        const double Fji = transposed(j);
        if (j < i && Fji != 0) return;
        const double a = Ai * Fij, b = mesh.patches[j].area * Fji;
        const double m = std::max(std::abs(a), std::abs(b));
        if (m <= 0) return;
        d.absolute_max = std::max(d.absolute_max, std::abs(a - b) / std::max(Ai, mesh.patches[j].area));
        if (a == 0 || b == 0) {
            ++d.pairs_one_sided;
            return;
        }
        const double rel = std::abs(a - b) / m;
        d.relative_max = std::max(d.relative_max, rel);
        d.relative_sum += rel;
        ++d.pairs_checked;
    });
    return d;
}

}  // namespace lambert::formfactor
