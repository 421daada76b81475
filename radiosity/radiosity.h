// Radiosity: the discrete rendering equation for Lambertian patches, per RGB channel c,
//
//   B_i = E_i + ρ_i Σ_j F_ij B_j,   i.e.   (I − diag(ρ) F) B = E,
//
// B and E in W/m² (exitance; radiance B/π), ρ ∈ [0, 1), F the form-factor matrix of the
// radiating patches (formfactor.h). Every solver stops when the relative residual
// ‖E + ρ∘(F B) − B‖ / ‖E‖ (Frobenius norm over patches and channels) is below `tol`, or at its
// iteration limit, and reports the residual history.
#pragma once

#include "formfactor/formfactor.h"
#include "meshing/patch_mesh.h"

#include <Eigen/Dense>

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace lambert::radiosity {

using Radiosity = Eigen::Matrix<double, Eigen::Dynamic, 3>;  // #R by 3: one row per patch, columns r, g, b

/// The processes one solve runs on (MPI ranks: cli/distributed.cpp; threads stand in for them in
/// the tests): which one this is, and the collectives the distributed solvers use. Each call is
/// made by every process, in the same order, and leaves every one with the same result.
class ProcessGroup {
  public:
    virtual ~ProcessGroup() = default;
    virtual std::uint32_t processes() const = 0;
    virtual std::uint32_t index() const = 0;  // this process's, 0 … processes() − 1
    /// Sums `values` over the processes, in place, on every one.
    virtual void sum(std::span<std::int64_t> values) const = 0;
    /// ORs `bits` over the processes, in place, on every one.
    virtual void bitwise_or(std::span<std::uint64_t> bits) const = 0;
    /// Every process's `mine`, concatenated in process order, on every one.
    virtual std::vector<std::uint64_t> concatenate(std::span<const std::uint64_t> mine) const = 0;
};

/// How the processes of a solve on distributed rows share their results (MPI ranks:
/// cli/distributed.cpp). Each holds the rows of F of its own patches (FormFactors::holds) and
/// computes those rows of F B; share() brings every process the others' rows. Each row is
/// computed by one process exactly as one process alone computes it, so the solution is the same
/// bits for any number of processes.
class Exchange {
  public:
    virtual ~Exchange() = default;
    /// M's rows that this process holds are computed: fills in the others from their processes.
    virtual void share(Radiosity &M) const = 0;
};

/// The linear system of one scene: F and, per radiating patch, ρ, E and the area.
struct System {
    const formfactor::FormFactors *F = nullptr;
    Radiosity rho, E;        // #R by 3
    Eigen::VectorXd area;    // #R
    /// Set where F holds only this process's rows: only solvers that say so (SolverInfo::distributed) run.
    const Exchange *exchange = nullptr;
    std::size_t size() const { return static_cast<std::size_t>(area.size()); }
};
System make_system(const PatchMesh &mesh, const formfactor::FormFactors &F);

/// F B, one column per channel (F holds every row).
Radiosity apply_F(const formfactor::FormFactors &F, const Radiosity &B);
/// F B of the system: where its rows are distributed, each process's rows shared (Exchange).
Radiosity apply_F(const System &system, const Radiosity &B);
/// Row i of F B: Σ_j F_ij B_j.
Eigen::RowVector3d gather_row(const formfactor::FormFactors &F, Eigen::Index i, const Radiosity &B);
/// x, or ∞ where x is not finite: a residual that overflowed (or is 0/0) compares as never
/// below a tolerance and prints as inf, not as nan or 0.
inline double finite_or_infinite(double x) { return std::isfinite(x) ? x : std::numeric_limits<double>::infinity(); }
/// ‖E + ρ∘(F B) − B‖ / ‖E‖ (∞ where it is not finite, so that no comparison with a tolerance passes).
double relative_residual(const System &system, const Radiosity &B);

struct Options {
    std::string solver = "direct";
    double tol = 1e-6;
    int max_iterations = 10000;  // sweeps (jacobi, gauss-seidel, block-gauss-seidel), iterations (bicgstab), or shots = this × #R (southwell)
    int max_shots = 0;           // southwell: stop after this many shots (0: no limit)
    double unshot_fraction = 0;  // southwell: stop when unshot power ≤ this fraction of the emitted power
};

struct Solution {
    Radiosity B;
    std::string solver;
    int iterations = 0;
    std::vector<double> residuals;  // relative residual after each iteration (or check)
    double seconds = 0;
    bool converged = false;
};

struct SolverInfo {
    const char *name;
    const char *description;
    Solution (*solve)(const System &, const Options &);
    bool distributed = false;  // solves on rows held by several processes (System::exchange)
};
/// Every solver, in the order `--help` lists them (radiosity/solvers.cpp).
std::span<const SolverInfo> solvers();
/// Solves with options.solver and fills in Solution::solver and ::seconds; InputError if there
/// is no such solver. The solve_* functions below leave those two fields to it.
Solution solve(const System &system, const Options &options);

/// The largest reflectance of any channel of any radiating patch.
double max_reflectance(const PatchMesh &mesh);
/// Before a solve on `patches` patches: where ρ_max is so close to 1 that `solver` would stop at
/// its limit short of its own rule, what it would need and a solver that does not (jacobi,
/// gauss-seidel, southwell and the hierarchy's sweeps reduce the error as ρ_max^k:
/// ln(tol) / ln(ρ_max) sweeps against max_iterations; the stochastic solvers as
/// stochastic_shortfall says), as a message for a warning; empty where it would not.
std::string slow_solver_warning(const std::string &solver, double rho_max, double tol, int max_iterations, std::size_t patches);

/// The sweeping solvers' stopping rule (jacobi, gauss-seidel, block-gauss-seidel), after sweep
/// `sweep` (from 0), whose relative change ‖ΔB‖/‖E‖ was `change`: records it; where it is below
/// tol, replaces it by the true residual (one more pass over F), which must be below tol too.
/// Returns whether the solve has converged.
bool sweep_converged(const System &system, const Options &options, Solution &out, int sweep, double change);
/// After sweeps that did not converge: the last change recorded replaced by the true residual.
void finish_sweeps(const System &system, Solution &out);

Solution solve_direct(const System &, const Options &);
Solution solve_jacobi(const System &, const Options &);
Solution solve_gauss_seidel(const System &, const Options &);
Solution solve_block_gauss_seidel(const System &, const Options &);
Solution solve_southwell(const System &, const Options &);
Solution solve_bicgstab(const System &, const Options &);

/// sqrt(Σ A ‖a − b‖² / Σ A ‖b‖²) over the rows (patches of `mesh`, in order) and channels: how
/// far solution a is from solution b, area-weighted, relative to b.
double relative_rms_difference(const PatchMesh &mesh, const Radiosity &a, const Radiosity &b);

/// Southwell's displayable estimate: B plus the ambient term ρ · (Σ A ΔB / Σ A) / (1 − ρ̄), where
/// ΔB is the unshot radiosity and ρ̄ the area-weighted mean reflectance (Cohen et al. 1988).
Radiosity with_ambient(const System &system, const Radiosity &B, const Radiosity &unshot);

/// Power balance in W (areas in m²: scene units² × meters_per_unit²), per channel:
/// emitted Σ A E, absorbed Σ A (1 − ρ)(F B), escaped Σ A B (1 − Σ_j F_ij). In a closed scene
/// with reciprocal F, emitted = absorbed + escaped at the solution.
struct EnergyBalance {
    RGB emitted{0.0}, absorbed{0.0}, escaped{0.0};
};
EnergyBalance energy_balance(const System &system, const Radiosity &B, double square_meters_per_unit2);

}  // namespace lambert::radiosity
