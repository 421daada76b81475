// The hierarchical and stochastic solutions' records as JSON (hierarchical.h, stochastic.h), shared by
// `radiosity` and `compare`; the one file of the module that includes nlohmann/json.hpp.
#include "radiosity/hierarchical.h"
#include "radiosity/stochastic.h"

#include <nlohmann/json.hpp>

namespace lambert::radiosity {

nlohmann::json describe(const HierarchicalSolution &s) {
    const HierarchicalStats &st = s.stats;
    return {
        {"epsilon", s.epsilon},
        {"min_area", s.min_area},
        {"passes", st.passes},
        {"links_per_pass", st.links_per_pass},
        {"refined_per_pass", st.refined_per_pass},
        {"links", {{"total", st.links}, {"element_element", st.element_links}, {"element_cluster", st.element_cluster_links},
                   {"cluster_element", st.cluster_element_links}, {"cluster_cluster", st.cluster_cluster_links}}},
        {"visibility", {{"full", st.full}, {"partial", st.partial}, {"hidden", st.hidden},
                        {"note", "by shadow rays between stratified points of the two nodes: none blocked is full, some partial, all hidden (factor 0, kept)"}}},
        {"nodes", {{"total", st.nodes}, {"clusters", st.clusters}, {"elements", st.elements}, {"leaves", st.leaves}}},
        {"error_estimate", st.error_estimate},
        {"error_bound_mean", st.error_bound_mean},
        {"error_bound_max", st.error_bound_max},
        {"error_estimate_note", "per leaf element, the oracle's bounds (W/m² of reflected exitance) summed over the links it gathers "
                                "through; error_estimate is their area-weighted mean over the area-weighted mean of B"},
        {"B_ref", s.B_ref},
        {"closure_scaled", st.closure_scaled},
        {"row_sums", {{"min", st.row_sum_min}, {"max", st.row_sum_max}}},
    };
}

nlohmann::json describe(const StochasticSolution &s) {
    return {
        {"method", s.method},
        {"batches", s.batches},
        {"rays", s.rays},
        {"rays_per_batch", s.rays_per_batch},
        {"incremental_iterations", s.incremental_iterations},
        {"error_estimate", s.error_estimate},
        {"target_error", s.target_error},
        {"error_estimate_history", s.record.residuals},
        {"error_estimate_note", "sqrt(sum A stderr^2 / sum A B^2) over patches and channels; each patch's stderr is the spread of the "
                                "independent batches / sqrt(batches): (B - truth) / stderr follows Student's t with batches - 1 degrees of freedom"},
        {"lost_share", s.lost_share},
        {"closed", s.closed},
        {"control_variate", {s.control_variate.x, s.control_variate.y, s.control_variate.z}},
        {"unreached_patches", s.unreached},
        {"unreached_note", "patches with rho > 0 that no ray reached in any batch: their stderr of 0 is not a certainty (more rays; a patch inside a solid is never reached)"},
    };
}

}  // namespace lambert::radiosity
