// The `adaptive` estimator: F_ij with visibility computed exactly, as the thermal view-factor
// codes do it (Walton's View3D: projection of the obstructions onto the receiver, polygon
// subtraction, adaptive integration over the emitter).
//
//   F_ij = 1/A_i ∫_{A_i} f(x) dA_x,  f(x) = F(x → visible part of A_j seen from x).
//
// Inner integral (exact): from a point x the patches that can block segments to A_j are those
// in the cone from x over A_j; each one is clipped to that cone and projected centrally from x
// onto A_j's plane, and the shadows are subtracted from A_j, leaving convex pieces whose
// point-to-polygon factors (Lambert's contour formula) sum to f(x).
// Outer integral (globally adaptive, as QUADPACK's): Gauss points on the part of A_i in front of
// A_j; each region carries its n × n rule (coarse) and the sum of its four children's (fine), and
// the region with the largest |fine − coarse| is split until their sum is within the tolerance.
// Regions with occluders in their shaft (the convex hull of the region and A_j) take 2 × 2
// points, the integrand being kinked there; the others `hybrid`'s separation order (≤ 4 × 4).
// Symmetry: the integral runs over the smaller patch, and F_ji = A_i F_ij / A_j exactly.
// The error estimate is Σ over the final regions of |fine − coarse|, the usual (conservative)
// bound of an adaptive rule; it is deterministic, not a standard error.
#include "formfactor/analytic.h"
#include "formfactor/estimators.h"
#include "formfactor/hemisphere/entry_geometry.h"
#include "formfactor/hemisphere/tolerances.h"
#include "formfactor/quadrature.h"
#include "formfactor/receiver.h"
#include "formfactor/refinement.h"

#include <algorithm>
#include <cmath>

namespace lambert::formfactor {

namespace {

constexpr int kRuleOrder = 2;    // Gauss points per axis in a region with occluders
constexpr int kMaxRegions = 1024;  // per pair
constexpr int kMaxRootLevels = 3;  // at most 4³ regions to start from
constexpr double kFloor = 1e-2;  // tolerance floor as a fraction of the unoccluded factor (mostly hidden pairs)

double polygon_area(std::span<const Point3> p) { return glm::length(vector_area(p)); }

using Result = RefinementTotals;  // the integral, its error estimate, the regions it took

/// A region of the adaptive integral: its rule (coarse), its children's rules and their sum (fine).
struct Cell {
    Region region;
    std::vector<std::uint32_t> occluders;
    std::array<double, 4> child_rules;
    double fine, error;
};

class Integrator {
  public:
    Integrator(const PatchGeometry &g, const Normal3 &outer_normal, const Plane &receiver_plane, Receiver &receiver,
               const Point3 &receiver_centroid)
        : g_(g), nx_(outer_normal), receiver_plane_(receiver_plane), receiver_(receiver), receiver_centroid_(receiver_centroid) {}

    /// Σ_k w_k f(x_k) · fraction over the region's n × n rule.
    double rule(const Region &r, std::span<const std::uint32_t> occluders, int order) {
        quadrature::patch_rule(r.corners.span(), order, nodes_);
        double sum = 0;
        for (const quadrature::Node &node : nodes_) sum += node.w * receiver_.visible_factor(node.x, nx_, occluders, g_);
        return sum * r.fraction;
    }

    /// Gauss points per axis for a region: with occluders the low order that suits a kinked
    /// integrand; without, the smooth integrand's order for the separation (`hybrid`'s), at most 4.
    int order(const Region &r, std::span<const std::uint32_t> occluders) const {
        if (!occluders.empty()) return kRuleOrder;
        return std::min(4, quadrature::separation_order(r.corners.span(), centroid(r), receiver_.polygon(), receiver_centroid_));
    }

    /// The unoccluded factor of a region, by the order `hybrid` uses for its separation.
    double unoccluded(const Region &r) {
        const int n = quadrature::separation_order(r.corners.span(), centroid(r), receiver_.polygon(), receiver_centroid_);
        quadrature::patch_rule(r.corners.span(), n, nodes_);
        double sum = 0;
        for (const quadrature::Node &node : nodes_)
            if (receiver_plane_.side(node.x) > 0) sum += node.w * analytic::contour_sum(node.x, nx_, receiver_.polygon());
        return sum * r.fraction;
    }

    /// The patches among `candidates` that reach into the region's shaft to the receiver.
    void occluders_of(const Region &r, std::span<const std::uint32_t> candidates, std::vector<std::uint32_t> &out) const {
        shaft_occluders(g_, r.corners.span(), receiver_plane_, receiver_.polygon(), candidates, out);
    }

    /// The integral over the regions `roots` (which tile the part of the outer patch in front of
    /// the receiver) by global adaptive refinement, as QUADPACK's: the region with the largest
    /// error estimate |fine − coarse| is split until the sum of the estimates is within
    /// tolerance · max(the running value, floor), or the region budget is spent.
    Result integrate(std::span<const Region> roots, const std::vector<std::uint32_t> &occluders, double tolerance, double floor) {
        std::vector<Cell> cells;
        RefinementTotals total;
        for (const Region &root : roots) {
            std::vector<std::uint32_t> own;
            if (roots.size() == 1) own = occluders;
            else occluders_of(root, occluders, own);
            const double coarse = rule(root, own, order(root, own));
            cells.push_back(make_cell(root, std::move(own), coarse));
            total.value += cells.back().fine;
            total.error += cells.back().error;
            ++total.regions;
        }
        auto more = [&](const RefinementTotals &t) { return t.error > tolerance * std::max(t.value, floor) && t.regions < kMaxRegions; };
        refine_worst_first(cells, total, more, [&](std::size_t worst, std::vector<Cell> &out) {
            const std::array<Region, 4> children = split(out[worst].region);
            const std::array<double, 4> child_coarse = out[worst].child_rules;
            const std::vector<std::uint32_t> parent_occluders = std::move(out[worst].occluders);
            for (int k = 0; k < 4; ++k) {
                std::vector<std::uint32_t> own;
                occluders_of(children[k], parent_occluders, own);
                out.push_back(make_cell(children[k], std::move(own), child_coarse[k]));
            }
        });
        return {total.value, std::max(0.0, total.error), total.regions};
    }

  private:
    static Point3 centroid(const Region &r) {
        Point3 c(0.0);
        for (const Point3 &p : r.corners.span()) c += p / double(r.corners.n);
        return c;
    }

    Cell make_cell(const Region &r, std::vector<std::uint32_t> occluders, double coarse) {
        Cell c{r, std::move(occluders), {}, 0, 0};
        const std::array<Region, 4> children = split(r);
        const int n = order(r, c.occluders);
        for (int k = 0; k < 4; ++k) c.fine += c.child_rules[k] = rule(children[k], c.occluders, n);
        c.error = std::abs(c.fine - coarse);
        // Light between every node: where none of the 20 nodes saw the receiver, both rules
        // agree on 0 whatever falls between them (a slit between two slats). The truth then lies
        // in [0, the factor to what some point of the region may see] (Receiver::lit_part),
        // which is the region's estimate; it is 0 where the region is proved to see nothing.
        if (c.fine == 0 && coarse == 0 && !c.occluders.empty()) c.error = receiver_.lit_bound(r, nx_, c.occluders, g_);
        return c;
    }

    const PatchGeometry &g_;
    Normal3 nx_;
    Plane receiver_plane_;
    Receiver &receiver_;
    Point3 receiver_centroid_;
    std::vector<quadrature::Node> nodes_;
};

}  // namespace

SymmetricEstimate adaptive_pair(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::uint32_t j, const Options &options,
                                PairDebug *debug) {
    if (!faces_each_other(mesh, g, i, j)) {
        if (debug) debug->culled = true;
        return {};
    }
    const double Ai = mesh.patches[i].area, Aj = mesh.patches[j].area;
    const bool swap = Aj < Ai || (Aj == Ai && j < i);  // integrate over the smaller patch (the same one for (i, j) and (j, i))
    const std::uint32_t s = swap ? j : i, l = swap ? i : j;
    const Patch &ps = mesh.patches[s], &pl = mesh.patches[l];
    Receiver receiver(g.polygon(l), pl.normal, plane_of(ps));
    if (receiver.empty()) return {};
    Integrator integrator(g, ps.normal, plane_of(pl), receiver, pl.centroid);
    // The outer patch's part in front of the receiver's plane (f = 0 behind it): the patch itself,
    // or a fan of triangles over the clipped polygon. Integrating over the whole patch instead would
    // let every Gauss point miss a thin strip in front.
    std::vector<Polygon3> parts;
    Polygon3 front;  // also the outer side of the pair's shaft
    const bool whole = front_part(g.polygon(s), plane_of(pl), parts, &front);
    std::vector<Region> roots;
    const double whole_area = polygon_area(g.polygon(s));
    if (g.feet[s].empty())
        for (const Polygon3 &part : parts) roots.push_back({part, whole ? 1.0 : polygon_area(part.span()) / whole_area});
    else {
        // Points under a foot (a patch lying on the outer one, facing it: a leg's bottom on the
        // floor, its top under the table) touch its solid and see nothing; where the foot's
        // plane ties with the receiver's (the leg's top and the underside), the receiver would
        // be seen through it. The front part is cut along the feet's sides and what lies under
        // a foot is left out.
        const hemisphere::RowPatch outer{g.polygon(s), ps.normal, plane_of(ps), g.diameter[s], hemisphere::kSceneEps * g.scene_diagonal};
        std::vector<std::vector<Plane>> feet;
        std::vector<Plane> cuts;
        for (const std::uint32_t k : g.feet[s]) {
            feet.push_back(hemisphere::foot_sides(g.polygon(k), mesh.patches[k].normal));
            cuts.insert(cuts.end(), feet.back().begin(), feet.back().end());
        }
        roots = hemisphere::regions_of(outer, parts, cuts);
        hemisphere::drop_under_feet(roots, feet, outer.scene_eps);
    }
    if (roots.empty()) return {};
    // Candidates: the patches in the shaft of the front part and the receiver.
    std::vector<std::uint32_t> candidates;
    Shaft shaft;
    if (shaft.build(front.span(), receiver.polygon())) g.bvh.collect(shaft, s, l, candidates);
    // A pair that the blockers hide whole: where their umbrae from the corners of the front part
    // cover the receiver (Receiver::lit_part), F = 0 exactly, without a rule.
    if (!candidates.empty() && !receiver.lit_part(front.span(), candidates, g)) {
        if (debug) debug->umbra = true, debug->occluders = static_cast<int>(candidates.size()), debug->outer_is_j = swap;
        return {};
    }
    // Largest-looking first (solid angle from the outer patch's centre): the first shadows then
    // cover most of what is hidden, leaving fewer pieces to cut and emptying hidden points early.
    {
        std::vector<std::pair<double, std::uint32_t>> keyed;
        keyed.reserve(candidates.size());
        for (std::uint32_t k : candidates) {
            const Vector3 d = mesh.patches[k].centroid - ps.centroid;
            keyed.push_back({-mesh.patches[k].area * std::abs(glm::dot(glm::normalize(d), mesh.patches[k].normal)) / glm::dot(d, d), k});
        }
        std::sort(keyed.begin(), keyed.end());
        for (std::size_t k = 0; k < keyed.size(); ++k) candidates[k] = keyed[k].second;
    }
    // An occluder at height h above the outer patch casts a shadow pattern on it that changes over
    // lengths of about h, and the adaptive rule's first nodes could all miss a window that narrow:
    // the roots start no larger than the lowest occluder's height (up to 4³ of them).
    if (!candidates.empty()) {
        const Plane outer = plane_of(ps);
        double height = 1e300;
        for (std::uint32_t k : candidates)
            for (const Point3 &p : g.polygon(k)) height = std::min(height, std::max(0.0, outer.side(p)));
        int levels = 0;
        while (levels < kMaxRootLevels && g.diameter[s] / double(1 << levels) > height) ++levels;
        for (int level = 0; level < levels; ++level) {
            std::vector<Region> finer;
            for (const Region &r : roots)
                for (const Region &c : split(r)) finer.push_back(c);
            roots = std::move(finer);
        }
    }
    const double unoccluded = integrator.unoccluded(Region::of(g.polygon(s)));
    const std::size_t n_candidates = candidates.size();
    const int order = integrator.order(roots[0], candidates);
    const Result r = integrator.integrate(roots, candidates, tolerance_of(options), kFloor * unoccluded);
    if (debug) {
        debug->quadrature_order = order;
        debug->occluders = static_cast<int>(n_candidates);
        debug->regions = r.regions;
        debug->unoccluded = swap ? unoccluded * Aj / Ai : unoccluded;
        debug->outer_is_j = swap;
    }
    // r is F_sl; G = A_s F_sl = A_i F_ij = A_j F_ji.
    const double G = ps.area * r.value, E = ps.area * r.error;
    return {{G / Ai, E / Ai}, {G / Aj, E / Aj}};
}

}  // namespace lambert::formfactor
