// The hierarchical solution's record as JSON (hierarchical.h), shared by `radiosity` and `compare`.
#include "radiosity/hierarchical.h"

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

}  // namespace lambert::radiosity
