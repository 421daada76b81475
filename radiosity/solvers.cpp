// The one table of solvers: the CLI's --solver choices and help come from it.
#include "core/error.h"
#include "radiosity/hierarchical.h"
#include "radiosity/radiosity.h"
#include "radiosity/stochastic.h"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace lambert::radiosity {

namespace {
constexpr std::array<SolverInfo, 6> kSolvers{{
    {"direct", "Eigen LU (dense) or SparseLU (sparse), per channel", solve_direct},
    {"jacobi", "gathering iterations B = E + ρ F B (under mpirun: on the ranks' rows of F, the same bits)", solve_jacobi, true},
    {"gauss-seidel", "gathering sweeps using new values at once", solve_gauss_seidel},
    {"block-gauss-seidel", "gauss-seidel within each MPI rank's rows, Jacobi between ranks (one process: gauss-seidel)",
     solve_block_gauss_seidel, true},
    {"southwell", "progressive refinement: shoot the most unshot power first (Cohen et al. 1988)", solve_southwell},
    {"bicgstab", "Eigen's BiCGSTAB Krylov solver, per channel", solve_bicgstab},
}};
}  // namespace

std::span<const SolverInfo> solvers() { return kSolvers; }

Solution solve(const System &system, const Options &options) {
    // The name and the wall time are filled in here, once for every solver.
    for (const SolverInfo &s : kSolvers)
        if (options.solver == s.name) {
            if (system.exchange && !s.distributed)
                throw InputError("--solver", std::string("solver ") + s.name + " needs the whole matrix on one process, not rows shared by several");
            const auto start = std::chrono::steady_clock::now();
            Solution solution = s.solve(system, options);
            solution.solver = s.name;
            solution.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            return solution;
        }
    std::string names;
    for (const SolverInfo &s : kSolvers) names += std::string(names.empty() ? "" : ", ") + s.name;
    throw InputError("--solver", "unknown solver '" + options.solver + "' (expected one of " + names + ")");
}

double max_reflectance(const PatchMesh &mesh) {
    double rho = 0;
    for (std::size_t i = 0; i < mesh.radiating_patches; ++i) rho = std::max(rho, max_component(mesh.surfaces[mesh.patches[i].surface].material.rho));
    return rho;
}

std::string slow_solver_warning(const std::string &solver, double rho_max, double tol, int max_iterations, std::size_t patches) {
    if (!(rho_max > 0 && rho_max < 1)) return "";
    char head[96];
    std::snprintf(head, sizeof head, "rho up to %.9g: solver %s needs ", rho_max, solver.c_str());
    std::string need;
    if (solver == "jacobi" || solver == "gauss-seidel" || solver == "block-gauss-seidel" || solver == "southwell" || solver == "hierarchical") {
        const double sweeps = std::log(tol) / std::log(rho_max);
        if (sweeps <= max_iterations) return "";
        char text[160];
        std::snprintf(text, sizeof text, "about %.3g sweeps to reach --tol %g (its error falls as rho^k), more than --max-iterations %d", sweeps, tol,
                      max_iterations);
        need = text;
    } else if (is_stochastic(solver)) {
        need = stochastic_shortfall(solver, rho_max);
        if (need.empty()) return "";
        need += ": its result would be biased low";
    } else {
        return "";  // direct and bicgstab do not sweep as ρ^k
    }
    return head + need +
           (patches <= kAutoDenseLimit ? "; --solver direct solves it in one go"
                                       : "; --solver direct (or bicgstab) solves it with the matrix, n^2 in memory: coarsen the mesh if it does not fit");
}

}  // namespace lambert::radiosity
