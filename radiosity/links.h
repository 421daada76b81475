// Internal to the hierarchical solver: what a link between two nodes carries, and the oracle
// that says whether it is fine enough (links.cpp).
//
// The oracle bounds the error a link can make in the receiver's reflected exitance ρ H, in
// W/m², at any point of the receiver, and a link is refined while that exceeds ε · B_ref, B_ref
// the emitted power over the radiating area (Σ A max_c E_c / Σ A):
// - a link with a cluster end: the light it carries, bounded from above (as in BF refinement,
//   Hanrahan, Salzman & Aupperle 1991; Smits, Arvo & Greenberg 1994),
//     T̂ = ρ_max(R) · cos⁺_max(R) · P̂_S / (π r_min²),
//   P̂_S the largest projected power Σ A max_c B_c cos⁺ of S over the cone of directions from S
//   toward R, cos⁺_max(R) the largest cosine at an element R over that cone (1 for a cluster),
//   r_min the gap between the bounding spheres (none: unbounded, refine). Projected powers of a
//   cluster are bounded by its axis sums (hierarchy.h), exact for normals along an axis. Where
//   every shadow ray passed, the error is T̂ times the relative error of carrying it between the
//   centres, min(1, 2 (r_R + r_S) / d); where some were blocked, T̂ itself, unless R is an
//   element that cannot split (min_area): then T̂ times the larger of that and the standard
//   error of the visible fraction. A shadow's edge across such an R is averaged over it
//   whatever the links do (the solution is constant on it), so refining the source only buys
//   more shadow rays; those, not the whole light, are what the link can still get wrong.
// - a link between two elements: ρ_max(R) · B_S times the spread of the unoccluded
//   point-to-polygon factor over R (the largest difference between the factor at R's 2 × 2
//   Gauss points and corners, and the link's own quadrature, and their mean): a receiver that
//   sees the source alike from all of its points gets the right light whatever its amount.
//   Where visibility is partial, the whole unoccluded factor instead (the shadow's edge is
//   unresolved), or for an R that cannot split, the factor times the visible fraction's
//   standard error, if that is larger than the spread; a partly visible link casts more rays
//   (up to 5 × in all) where that error would exceed the threshold.
// Not the power (× A_R) that Hanrahan et al. bound: that lets an element 100 times smaller be
// 100 times as wrong, and in the furnace box the leaves at the cube's corners, linked through
// every ancestor with such errors of one sign, gathered 1.41 times what they see at ε = 1e-6.
#pragma once

#include "core/ray_scene.h"
#include "radiosity/hierarchy.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace lambert::radiosity::hr {

struct LinkOptions {
    int element_rays = 16;  // shadow rays of a link between two elements
    int cluster_rays = 8;   // of a link with a cluster end
    std::uint64_t seed = 0;
    double B_ref = 0;       // W/m²: the emitted power over the radiating area (the oracle's scale)
};

/// The rays a visibility test casts for `rays` asked: a square number of strata, at least 1.
inline int stratified_count(int rays) {
    const int side = std::max(1, static_cast<int>(std::lround(std::sqrt(double(rays)))));
    return side * side;
}

class LinkBuilder {
  public:
    LinkBuilder(Hierarchy &h, const lambert::Visibility &visibility, const LinkOptions &options)
        : h_(h), visibility_(visibility), options_(options) {}

    /// What to do with a pair R ← S (R ≠ S).
    enum class Decision { accept, split_receiver, split_source, cull };
    struct Outcome {
        Decision decision = Decision::cull;
        Link link;           // decision == accept
        double error = 0;    // the oracle's bound on the power the accepted link can misplace
        bool blocked = false;  // every shadow ray was blocked (the link is kept, with factor 0)
    };
    /// Evaluates a new pair: culls it where the two face away from each other, splits where the
    /// oracle's bound exceeds `threshold` and one of them can be split, else makes the link (its
    /// factor, its visibility by shadow rays, seeded by the two nodes' keys).
    Outcome evaluate(NodeRef R, NodeRef S, double threshold);
    /// The oracle's bound for a link made before, with the sources' exitance as it is now.
    double error(NodeRef R, const Link &link) const;
    /// Which side to split, where the bound is too large: the larger (bounding sphere) of the
    /// two that can be split; accept where neither can.
    Decision split_choice(NodeRef R, NodeRef S) const;

  private:
    double cluster_bound(NodeRef R, NodeRef S) const;
    /// The relative error of carrying light between the nodes' centres, min(1, 2 (r_R + r_S) / d).
    double centre_error(NodeRef R, NodeRef S) const;
    /// The kernel-weighted visible fraction by `rays` shadow rays, seeded by the two keys and
    /// `salt`; `sigma` gets its standard error as a binomial's, √(p (1 − p) / rays) (stratified
    /// rays do better), 0 where no ray or every ray was blocked.
    float visible_fraction(NodeRef R, NodeRef S, int rays, Sight &sight, double &sigma, std::uint64_t salt = 0) const;
    /// Whether R is an element that cannot split: a shadow across it is its own average, and what
    /// a partly visible link to it can err by is the visible fraction's noise, not the whole light.
    bool atomic(NodeRef R) const { return !R.is_cluster() && !h_.can_split(h_.elements[R.index()]); }
    bool faces(NodeRef R, NodeRef S) const;
    Hierarchy &h_;
    const lambert::Visibility &visibility_;
    LinkOptions options_;
};

}  // namespace lambert::radiosity::hr
