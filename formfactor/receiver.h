// Internal to formfactor/: the exact factor from a point to the part of a patch that none of a
// set of occluders hides (as Walton's View3D computes it: projection of the obstructions onto
// the receiver and polygon subtraction). The `adaptive` estimator integrates it over the outer
// patch; `hemisphere` uses it to refine single entries of a row (hemisphere/row_alone.cpp).
#pragma once

#include "formfactor/estimators.h"
#include "formfactor/quadrature.h"
#include "formfactor/shaft.h"

#include <optional>
#include <span>
#include <utility>
#include <vector>

namespace lambert::formfactor {

/// The receiver A_l as seen from the outer patch's plane, and scratch space for f(x).
class Receiver {
  public:
    /// The part of the receiver polygon in front of the outer patch's plane.
    Receiver(std::span<const Point3> polygon, const Normal3 &normal, const Plane &outer_plane);
    bool empty() const { return J_.n < 3 || area_ <= 0; }
    std::span<const Point3> polygon() const { return J_.span(); }

    /// f(x): the factor from x (on a patch of normal nx) to the part of the receiver that none
    /// of the occluders hides. From x, each occluder is clipped to the cone over the receiver and
    /// projected centrally onto its plane, and the shadows are subtracted from it, leaving convex
    /// pieces whose point-to-polygon factors (Lambert's contour formula) sum to f(x). An occluder
    /// of a convex solid (PatchGeometry::solid_corners) lying wholly between x's level and the
    /// receiver's plane brings the solid's outline instead, once for all its patches.
    /// `shadowed`, when given, is set if some occluder's shadow falls on the receiver.
    double visible_factor(const Point3 &x, const Normal3 &nx, std::span<const std::uint32_t> occluders, const PatchGeometry &g,
                          bool *shadowed = nullptr);

    /// Where every node of a rule over a convex region saw none of the receiver, light may still
    /// fall between the nodes. lit_part bounds it: it leaves in the pieces the part of the
    /// receiver that some point of the region may see, J minus each blocker's umbra. A point y of
    /// J that a convex blocker hides from every corner of the region is hidden from every point of
    /// it, the points whose segments to y cross the blocker being convex (the cone from y over
    /// it); the umbra is the intersection of the blocker's shadows from the corners. Blockers are
    /// the occluders' convex solids, their faces (PatchGeometry::face_polygon), else the patches;
    /// a corner on J's plane takes the shadows' limits from just above it (foot_shadow). A region
    /// inside a convex shell sees nothing outside it, nor is anything inside seen from outside.
    /// False when nothing is left: the region sees none of the receiver.
    bool lit_part(std::span<const Point3> region, std::span<const std::uint32_t> occluders, const PatchGeometry &g);
    /// The factor from x to the pieces lit_part left (an upper bound on f(x) for x in its region).
    double lit_factor(const Point3 &x, const Normal3 &nx);
    /// An upper bound on ∫ f over region r (of a patch of normal nx) as a fraction of the patch,
    /// for a region whose rules' nodes saw nothing: the integral of lit_factor, by the order the
    /// separation takes (the integrand is unoccluded there); 0 where lit_part leaves nothing.
    double lit_bound(const Region &r, const Normal3 &nx, std::span<const std::uint32_t> occluders, const PatchGeometry &g);

    /// Where no node of a rule over a convex region saw an occluder's shadow on the receiver,
    /// the shadows may still fall between the nodes. penumbra_bound bounds what they take: an
    /// occluder point b hides from a point x of the region the point of J's plane on the ray
    /// from x through b, a linear-fractional map of x where b lies below every corner's level,
    /// so it lands in the convex hull of b's shadows from the corners. Each occluder's shadows
    /// from every point of the region thus lie in the hull of its shadows from the corners (its
    /// penumbra), and f is at least the factor to J minus the penumbrae. Returns an upper bound
    /// on ∫ (factor to J − f) over the region as a fraction of the patch, by the order the
    /// separation takes (the integrand is unoccluded there), 0 where the penumbrae miss J; none
    /// where an occluder reaches a corner's level or a corner is not in front of J.
    std::optional<double> penumbra_bound(const Region &r, const Normal3 &nx, std::span<const std::uint32_t> occluders, const PatchGeometry &g);

  private:
    struct Piece {  // a convex polygon in the receiver's plane, by its (u, v) coordinates
        std::uint32_t first, count;
    };
    Point2 to_plane(const Point3 &p) const { return {glm::dot(p - o_, u_), glm::dot(p - o_, v_)}; }
    void subtract();
    /// Subtracts shadow_ (snapped, either orientation) from the pieces, where it is no sliver:
    /// sets `hidden` and *shadowed. False when nothing of J is left.
    bool cast(bool *shadowed, bool &hidden);
    /// shadow_ := the shadow of convex solid `shell` (PatchGeometry::solid_corners) on J's plane
    /// from x (dx: x's height above it), empty where it misses J; false where the solid does not
    /// lie wholly between x's level and J's plane with x outside it.
    bool solid_shadow(const Point3 &x, double dx, const PatchGeometry &g, int shell);
    bool disjoint(const Point2 *p, std::size_t n) const;
    /// shadow_ := the convex hull of n points (sorted in place), corners within the snap distance merged.
    void hull_shadow(Point2 *points, int n);
    /// The factor from x to the pieces (Lambert's contour formula summed over them).
    double pieces_factor(const Point3 &x, const Normal3 &nx);
    /// pieces_ := J whole.
    void whole_pieces();
    /// ∫ f over region r as a fraction of its patch, by the Gauss order the separation from J
    /// takes (f smooth there: a factor to fixed polygons).
    template <class Integrand>
    double separation_rule(const Region &r, Integrand &&f);
    /// shadow_ := the central projection from c (at height dc above J's plane) of the points of
    /// the convex polygon p between J's plane and c's level, counter-clockwise; empty where that
    /// is edge on or nothing.
    void project_from(const Point3 &c, double dc, std::span<const Point3> p);
    /// shadow_ := for c on J's plane, the limit of the shadows of the convex polygon p from
    /// points above c as they come down to it: where p rises from a segment [a, b] of J's plane
    /// (a fin's foot on a base), the points of the plane behind [a, b] seen from c; else empty.
    void foot_shadow(const Point3 &c, std::span<const Point3> p);
    /// shadow_ := the shadow from c (at height dc above J's plane) of the part of convex solid
    /// `shell` between J's plane and c's level, by the occluders among its patches; false where
    /// c is not outside the solid.
    bool slab_shadow(const Point3 &c, double dc, const PatchGeometry &g, int shell, std::span<const std::uint32_t> occluders);
    /// umbra_ ∩= shadow_ (both convex, counter-clockwise).
    void intersect_umbra();
    /// pieces_ minus umbra_ where it is no sliver; false when nothing of J is left.
    bool cast_umbra();
    /// shadow_lo_, shadow_hi_ := shadow_'s bounding box.
    void shadow_box();
    /// pieces_ minus shadow_ (convex, counter-clockwise).
    void subtract_shadow();
    template <class Side>
    void clip2(const std::vector<Point2> &in, Side side, std::vector<Point2> &out) const;
    void emit(const Point2 *p, std::size_t n);

    Polygon3 J_;
    Normal3 n_;
    Point3 o_{0.0}, centroid_{0.0};
    Vector3 u_{0.0}, v_{0.0};
    Point2 shadow_lo_{0.0}, shadow_hi_{0.0};
    double d_ = 0, area_ = 0, snap_ = 0;
    std::vector<Point2> J2_, verts_, next_verts_, shadow_, current_, outside_, kept_, umbra_, hull_points_;
    std::vector<Piece> pieces_, next_pieces_;
    std::vector<Point3> lifted_;
    std::vector<std::pair<int, bool>> solids_;  // per visible_factor call: the solids met, and whether their outline was cast
    std::vector<quadrature::Node> nodes_;  // lit_bound's rule
};

/// The patches among `candidates` that reach into the shaft (convex hull) of the part of
/// `region` in front of the receiver's plane and the receiver polygon, in the candidates' order.
void shaft_occluders(const PatchGeometry &g, std::span<const Point3> region, const Plane &receiver_plane,
                     std::span<const Point3> receiver, std::span<const std::uint32_t> candidates, std::vector<std::uint32_t> &out);

}  // namespace lambert::formfactor
