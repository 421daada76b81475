// Hierarchical radiosity with clustering: B = E + ρ H without an n × n matrix.
//
// Hanrahan, Salzman & Aupperle (1991) for the hierarchy below the input patches and the links,
// Smits, Arvo & Greenberg (1994) and Sillion (1995) for clusters above them: the input patches
// are grouped by a bounding-volume hierarchy, each patch splits into four on demand, and light
// moves along links between nodes of either hierarchy that the refinement oracle (links.h)
// found fine enough for ε. A link between two elements carries F_RS (the exact point-to-polygon
// factor at Gauss points of R, times the visible fraction by shadow rays); a link with a cluster
// end carries light as point to point between the nodes' centres, the cluster's radiant
// intensity summed over its patches by their own cosines, and what arrives at a cluster
// handed to each of its patches by its own cosine (α-transport). Memory is O(nodes + links).
//
// The solve: Jacobi sweeps over the links (every node gathers from the exitance of the last
// sweep, then push–pull: irradiance pushed down to the leaves, B = E + ρ H there, area averages
// pulled up), interleaved with refinement: refine with B as it is, solve, refine again with the
// new B, until a pass refines at most 0.1 % of the links (or the pass limit). Deterministic: the links of a node are
// refined in one order by one task, every shadow ray is seeded by the two nodes' keys, and every
// sum runs in tree order, so the result is the same bits for any thread count. On several
// processes (HierarchicalOptions::sharing) each owns a contiguous run of the input patches in
// cluster order and refines and gathers the links of their elements and clusters; the clusters
// that straddle two runs (the root alone for two processes) every process refines alike. After
// each pass the processes exchange their splits, so every one holds the whole tree; after each
// sweep, their elements' new B. Each link is thus refined and evaluated as by one process, each
// sum taken in the same order: the same bits for any number of processes.
#pragma once

#include "core/ray_scene.h"
#include "meshing/patch_mesh.h"
#include "radiosity/radiosity.h"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace lambert::radiosity {

struct HierarchicalOptions {
    double epsilon = 3e-2;    // a link may err by at most ε × the emitted power per radiating area, in ρH (links.h)
    double min_area = 0;      // smallest element (scene units²); 0: 1e-4 × the radiating area
    double tol = 1e-6;        // Jacobi sweeps stop at a relative change ‖ΔB‖ / ‖E‖ below this (area-weighted)
    int max_iterations = 1000;  // sweeps per solve
    int max_passes = 8;       // refinement passes
    double settled = 1e-3;    // refinement ends at a pass that refines at most this share of the links (0: none)
    int element_rays = 16;    // shadow rays per link between two elements
    int cluster_rays = 8;     // per link with a cluster end
    bool closure = true;      // scale each leaf's gathered light so its links' factors sum to 1 in a closed scene, to at most 1 in an open one
    std::uint64_t seed = 0;
    int threads = 0;          // 0: all cores
    bool progress = true;     // a line per pass and solve on stderr
    std::size_t max_memory = 0;  // bytes; 0: 80 % of the available memory
    // A run on several processes (MPI ranks): each refines and sweeps the links of its own run
    // of input patches (in cluster order); each sweep they share their elements' B, each pass
    // their splits. Every process gets one process's solution, bit for bit.
    const ProcessGroup *sharing = nullptr;
};
/// min_area as the options give it, or its default for this mesh.
double min_element_area(const PatchMesh &mesh, const HierarchicalOptions &options);

struct HierarchicalStats {
    int passes = 0;
    std::size_t nodes = 0, clusters = 0, elements = 0, leaves = 0;
    // Links at the end, by kind; how their visibility was decided.
    std::size_t links = 0, element_links = 0, element_cluster_links = 0, cluster_element_links = 0, cluster_cluster_links = 0;
    std::size_t full = 0, partial = 0, hidden = 0;  // hidden: every shadow ray blocked (factor 0)
    std::size_t blocked = 0;  // links made hidden, over all passes
    std::size_t shadow_rays = 0;
    std::vector<std::size_t> links_per_pass, refined_per_pass;
    // The oracle's bounds summed over the links each leaf gathers through (W/m² of ρH): their
    // area-weighted mean over that of max_c B (error_estimate), the mean and the largest.
    double error_estimate = 0, error_bound_mean = 0, error_bound_max = 0;
    std::size_t peak_bytes = 0;  // the process's peak resident memory (VmHWM)
    std::size_t hierarchy_bytes = 0;  // this process's
    // On several processes: their number, and this one's seconds in the exchanges (the wait for
    // the slowest included) and the bytes it received in them.
    std::uint32_t processes = 1;
    double exchange_seconds = 0, exchange_bytes = 0;
    bool closure_scaled = false;  // closed scene: every leaf's gathered light scaled so its links' factors sum to 1
    double row_sum_min = 0, row_sum_max = 0;  // Σ of the links' factors per leaf (area-weighted over it), before scaling
};

struct HierarchicalSolution {
    PatchMesh elements;              // the leaf elements as a patch mesh (the input's surfaces), in input-patch order
    std::vector<std::uint32_t> element_patch;  // per leaf, its input patch
    Radiosity B;                     // per leaf
    Radiosity H;                     // per leaf: irradiance gathered
    Radiosity row_sums;              // per leaf (in all three columns): Σ of the link factors it gathers through
    std::vector<double> error_bound;  // per leaf: the oracle's bounds (W/m² of ρH) summed over the links it gathers through
    Radiosity patch_B;               // per input (radiating) patch: the area average of its leaves
    Solution record;                 // solver "hierarchical", sweeps, relative changes, converged
    HierarchicalStats stats;
    double epsilon = 0, min_area = 0;
    double B_ref = 0;  // W/m²: the emitted power over the radiating area; links err by at most ε B_ref
};

/// Solves the scene's radiosity hierarchically on the input patches of `mesh`; `visibility` is
/// the ray scene of the whole mesh (obstruction-only patches block).
HierarchicalSolution solve_hierarchical(const PatchMesh &mesh, const Visibility &visibility, const HierarchicalOptions &options);

/// `--solver auto`: the dense path (an n² matrix, an n³ LU) up to this many radiating patches,
/// where it takes seconds; the hierarchy beyond.
constexpr std::size_t kAutoDenseLimit = 3000;
/// The solver `auto` picks for n radiating patches: `dense` (the caller's dense solver) or "hierarchical".
inline std::string auto_solver(std::size_t n, const std::string &dense) { return n <= kAutoDenseLimit ? dense : "hierarchical"; }

/// The solution's record for solution.json and metrics.json: ε, passes, links by kind and by
/// visibility, nodes, the oracle's error estimate, B_ref, closure, row sums (describe.cpp).
nlohmann::json describe(const HierarchicalSolution &solution);

/// Power balance in W, as energy_balance computes it for a matrix: emitted Σ A E, absorbed
/// Σ A (1 − ρ) H, escaped Σ A B (1 − Σ factors), over the leaves.
EnergyBalance energy_balance(const HierarchicalSolution &solution, double square_meters_per_unit2);

}  // namespace lambert::radiosity
