// Stochastic radiosity: B = E + ρ F B solved by shooting rays, with no form factor stored.
// Memory O(patches), cost O(rays · log patches), and every patch gets a standard error.
//
// Two estimators, independent of each other (Neumann et al. 1995; Bekaert, Neumann, Sbert et
// al. 1998; Bekaert's thesis 1999, chapters 4–5):
//  - stochastic Jacobi: power P = A B is shot, each ray carrying the power of the patch it
//    leaves to the patch it hits first (the hit j receives ρ_j × the ray's power). Rays leave
//    patches in proportion to the power shot, systematically over the patches (one random
//    offset, so a patch gets ⌊·⌋ or ⌈·⌉ of its expected count) and stratified over each patch
//    in position and in (cosine-weighted) direction. First incremental iterations shoot the
//    unshot power of the last (rays ∝ that power) until what is left is 10⁻⁶ of the emitted;
//    then regular iterations re-estimate the whole solution from the running average of the
//    ones before (P ← Φ_E + ρ × shoot(P)) and the batch's result is their average. In a closed
//    scene (every ray hits a radiating front face) the regular iterations shoot P − c A, c the
//    area-weighted median of B, and add c A_j to what every patch j receives: a constant
//    control variate, exact because a closed scene's rows of F sum to 1.
//  - random walk: a shooting collision estimator. Particles leave the emitters in proportion
//    to their power (stratified as above) and score their power at every patch they hit;
//    they survive with probability max_c ρ_c and are reweighted by ρ_c / max_c ρ_c.
//
// Both run `batches` independent batches (streams seeded by the batch); B is their mean and
// the standard error of each patch and channel is their sample standard deviation / √batches,
// so (B − truth) / stderr follows Student's t with batches − 1 degrees of freedom. The run stops
// at the ray budget, or with a target at the first batch (no fewer than `batches`) whose
// estimated relative RMS error sqrt(Σ A σ² / Σ A B²) is at most the target.
//
// Same seed, same bits for any thread count: every ray draws from a stream named by its batch,
// iteration, patch and index, and the power it delivers is added as a 64-bit fixed-point
// integer (a ray's share of its patch's power, quantised to 2⁻³², scaled by the iteration's
// power per ray), so sums do not depend on the order in which rays finish.
#pragma once

#include "core/ray_scene.h"
#include "meshing/patch_mesh.h"
#include "radiosity/radiosity.h"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <span>
#include <string>

namespace lambert::radiosity {

// A distributed stochastic solve (StochasticOptions::sharing, a ProcessGroup: radiosity.h)
// shares each pass's rays: each process shoots its blocks of them (every ray is seeded by its
// index, whoever shoots it), and what they deliver, integer sums of fixed-point shares, is added
// across the processes before it is read. Every process then holds the same tally as one
// process alone, so the solution is the same bits for any number of processes.

struct StochasticOptions {
    std::string method = "stochastic-jacobi";  // or "random-walk"
    std::uint64_t rays = 0;      // total ray budget; 0: kDefaultRaysPerPatch per radiating patch (at least 2²²)
    double target_error = 0;     // > 0: run batches until the estimated relative RMS error is at most this
    int batches = 8;             // independent batches (at least, with a target); the standard errors come from their spread
    int max_batches = 10000;     // with a target: give up (not converged) after this many
    int regular_iterations = 16;  // stochastic Jacobi: regular iterations per batch
    double incremental_share = 0.1;  // stochastic Jacobi: about this share of a batch's rays goes to the incremental iterations
    bool control_variate = true;  // stochastic Jacobi: the constant control variate where the scene is closed
    std::uint64_t seed = 0;
    int threads = 0;             // 0: all cores
    bool progress = true;        // a progress line per batch on stderr
    const ProcessGroup *sharing = nullptr;  // a run on several processes: which rays are this one's
};
inline constexpr std::uint64_t kDefaultRaysPerPatch = 1024;

struct StochasticSolution {
    Radiosity B;         // per radiating patch: the mean over batches
    Radiosity stderr_B;  // per radiating patch: the standard error of B (t with batches − 1 degrees of freedom)
    Radiosity H;         // per radiating patch: the irradiance (W/m²), the mean over batches
    Solution record;     // solver, iterations = batches, residuals = the error estimate after each batch, converged (its B is left empty: B above)
    std::string method;
    int batches = 0;
    std::uint64_t rays = 0;           // cast, over all batches
    std::uint64_t rays_per_batch = 0;  // the budget of each batch
    int incremental_iterations = 0;    // stochastic Jacobi: in the first batch
    double error_estimate = 0;        // sqrt(Σ A σ² / Σ A B²) over patches and channels
    double target_error = 0;
    double lost_share = 0;            // share of rays that hit no radiating front face (escaped, back faces, obstructions)
    bool closed = false;              // at most 1e-6 of the first batch's rays lost: the control variate is exact
    RGB control_variate{0.0};         // c (W/m²) of the first batch's regular iterations; 0 where not used
    std::size_t unreached = 0;        // patches with ρ > 0 that every batch gave the same B: no ray reached them, their σ = 0 says nothing
    std::size_t peak_bytes = 0;
};

/// The stochastic solvers' names, for --solver.
bool is_stochastic(const std::string &solver);

/// Where ρ_max is so close to 1 that `method` would stop short of its own rule (stochastic
/// Jacobi's incremental iterations until 10⁻⁶ of the power is unshot, a random walk's particles
/// until absorbed), what it would need against its limit, as "N incremental iterations, more than
/// its M"; empty where it does not.
std::string stochastic_shortfall(const std::string &method, double rho_max);

/// Solves the scene's radiosity by the method in `options` on the radiating patches of `mesh`;
/// `visibility` is the ray scene of the whole mesh (obstruction-only patches block).
StochasticSolution solve_stochastic(const PatchMesh &mesh, const Visibility &visibility, const StochasticOptions &options);

/// The solution's record for solution.json and metrics.json (describe.cpp).
nlohmann::json describe(const StochasticSolution &solution);

/// Power balance in W: emitted Σ A E, absorbed Σ A (1 − ρ) H, and escaped as the rest (what
/// leaves a scene in expectation: the estimator conserves power).
EnergyBalance energy_balance(const StochasticSolution &solution, const PatchMesh &mesh, double square_meters_per_unit2);

}  // namespace lambert::radiosity
