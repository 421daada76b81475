// Each subcommand registers itself on the CLI11 app: an options struct bound to its flags,
// explicit checks of flag combinations, and one library call (pbrt's cmd/ pattern).
#pragma once

#include "formfactor/formfactor.h"
#include "meshing/patch_mesh.h"
#include "radiosity/hierarchical.h"
#include "radiosity/stochastic.h"

#include <CLI/CLI.hpp>

#include <functional>

namespace lambert::cli {

void register_scenes(CLI::App &app);
void register_mesh(CLI::App &app);
void register_formfactor(CLI::App &app);
void register_radiosity(CLI::App &app);
void register_pathtrace(CLI::App &app);
void register_compare(CLI::App &app);
void register_demo(CLI::App &app);

/// Common to every command that writes output.
struct CommonOptions {
    bool quiet = false;
};
void add_common(CLI::App &command, CommonOptions &options);

/// --max-edge H | --patches N. Neither: every face one patch (`faces as they are`).
/// Checks of numeric flags whose messages say what was expected, and that refuse NaN and ±∞
/// (CLI11's PositiveNumber and Range let NaN through and print the range of a double).
CLI::Validator positive();                      // a finite number > 0
CLI::Validator non_negative();                  // a finite number ≥ 0
CLI::Validator thread_count();                  // --threads: a whole number >= 0; beyond the cores, the cores (with a warning)
CLI::Validator filter_width();                  // a filter radius or σ in pixels: (0, 64]
CLI::Validator in_range(double lo, double hi);  // a finite number in [lo, hi]

struct MeshFlags {
    double max_edge = 0;
    int patches = 0;
    bool given() const { return max_edge > 0 || patches > 0; }
    MeshingOptions meshing() const;
    /// The scene meshed by these flags. Where no size is given and faces had to be split (a
    /// corner of another face on an edge, or more than four corners), says so on stderr unless
    /// quiet: the patches are then not the file's faces one for one.
    PatchMesh mesh(const Scene &scene, bool quiet, double max_memory_gb = 0) const;
};
void add_mesh_flags(CLI::App &command, MeshFlags &flags, const std::string &default_text);

/// The form-factor flags of `formfactor` and `radiosity`.
struct FormFactorFlags {
    std::string method = "hybrid";
    int samples = 0;
    double tolerance = 0;  // adaptive, hemisphere; 0: the method's default
    std::uint64_t seed = 0;
    int threads = 0;
    std::string reciprocity = "none", closure = "none", storage = "auto";
    double max_memory_gb = 0;
    bool keep_partial = false;  // formfactor only
    formfactor::Options options(bool progress) const;
    /// Whether --reciprocity or --closure asks for a correction.
    bool corrects() const { return reciprocity != "none" || closure != "none"; }
    /// --reciprocity average / --closure scale on a computed matrix; returns what was done.
    /// `rows`: under mpirun with the rows kept on the ranks, which correct their own rows together.
    std::string correct(formfactor::FormFactors &F, const PatchMesh &mesh, const formfactor::RowDistribution *rows = nullptr) const;
};
void add_formfactor_flags(CLI::App &command, FormFactorFlags &flags);
/// --solver and the hierarchy's and the stochastic solvers' flags, of `radiosity` and `compare`:
/// the dense solvers, `hierarchical`, `stochastic-jacobi`, `random-walk` and `auto` (the dense solver `dense_default` up to kAutoDenseLimit patches,
/// the hierarchy beyond).
struct SolverFlags {
    std::string solver = "auto";
    double tol = 1e-6;
    int max_iterations = 10000;
    double epsilon = radiosity::HierarchicalOptions{}.epsilon, min_area = 0;  // hierarchical
    int max_passes = 8;
    std::uint64_t rays = 0;  // stochastic: total budget (0: the default)
    double target_error = 0;
    int ray_batches = radiosity::StochasticOptions{}.batches;
    int max_batches = radiosity::StochasticOptions{}.max_batches;
    /// The solver for n radiating patches: `solver`, or what auto chooses.
    std::string choose(std::size_t n, const std::string &dense_default = "direct") const {
        return solver == "auto" ? radiosity::auto_solver(n, dense_default) : solver;
    }
    radiosity::HierarchicalOptions hierarchical(const FormFactorFlags &ff, bool progress) const;
    radiosity::StochasticOptions stochastic(const FormFactorFlags &ff, bool progress) const;
};
void add_solver_flags(CLI::App &command, SolverFlags &flags);

/// patches.csv as `radiosity` writes it, one row per radiating patch
/// (id,surface,area,B_r,B_g,B_b,E_r,E_g,E_b,rho_r,rho_g,rho_b), plus stderr_r,g,b when
/// `stderr_of` is given (`pathtrace --patch-estimates`): the two compare column by column.
std::string patch_table_csv(const PatchMesh &mesh, const std::function<RGB(std::size_t)> &B,
                            const std::function<RGB(std::size_t)> &stderr_of = {});

/// The Matrix Market header lines that mark an interrupted (--keep-partial) matrix and list
/// its computed rows (1-based, 20 a line).
std::string partial_rows_comment(const formfactor::FormFactors &F, const std::string &what);

}  // namespace lambert::cli
