// Internal to formfactor/: convex polygons, plane clipping, and shaft culling (Haines & Wallace,
// "Shaft culling for efficient ray-cast radiosity", 1991) with the exact shaft: the convex hull
// of two patches. Only a polygon that reaches into the hull's interior can block a segment
// between the two patches, so the `adaptive` estimator clips only those.
#pragma once

#include "core/math.h"

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace lambert::formfactor {

/// A convex polygon of at most 32 corners (a quad clipped by 28 planes).
struct Polygon3 {
    std::array<Point3, 32> v;
    int n = 0;
    std::span<const Point3> span() const { return {v.data(), static_cast<std::size_t>(n)}; }
};

/// The plane n·p = d; "inside" is n·p − d > 0.
struct Plane {
    Vector3 n{0.0};
    double d = 0;
    double side(const Point3 &p) const { return glm::dot(n, p) - d; }
};

/// The part of a convex polygon with side(p) > offset (Sutherland–Hodgman; at most one corner
/// more than it had).
void clip(std::span<const Point3> polygon, const Plane &h, double offset, Polygon3 &out);

/// The part of a convex polygon in front of a plane (side > 0) as polygons of 3 or 4 corners
/// that quadrature rules take: the polygon itself when the plane cuts nothing off, else a fan of
/// triangles over the clipped polygon. Empty when nothing is in front. Returns whether the
/// polygon came out whole; `front`, if given, receives the front part as one polygon.
bool front_part(std::span<const Point3> polygon, const Plane &h, std::vector<Polygon3> &out, Polygon3 *front = nullptr);

/// The convex hull of n points in the plane, counter-clockwise, corners where the boundary goes
/// straight on left out (Andrew's monotone chain): written to `out` (room for n + 1 points: each
/// point between the leftmost and the rightmost goes to one chain only, by its side of the line
/// through them), its size returned. Sorts `points`. The orientation tests are plain double determinants, not exact
/// predicates: a corner within rounding of the line through its neighbours may be kept or left
/// out, which moves the outline by rounding only. Nothing downstream depends on the decision
/// (the hull is an outline to insert into a view, not a topology), so it needs no exactness.
int convex_hull(Point2 *points, int n, Point2 *out);

/// Appends to `out` the fan of triangles from a convex polygon's first corner, leaving out those
/// of zero area.
void fan(std::span<const Point3> polygon, std::vector<Polygon3> &out);

/// A piece of a patch for an adaptive rule: 3 or 4 corners, and its area over the patch's.
struct Region {
    Polygon3 corners;
    double fraction = 1;
    /// The whole polygon (3 or 4 corners) as a region of the given fraction.
    static Region of(std::span<const Point3> polygon, double fraction = 1);
};

/// A region's four children: a triangle's midpoint triangles, a quad's quads through the
/// bilinear map's midpoints (so the children of a planar quad are planar quads).
std::array<Region, 4> split(const Region &r);

/// The convex hull of two convex planar polygons as the intersection of its facets' half-spaces:
/// the polygons' own planes and every plane through an edge of one and a corner of the other
/// that has all corners on one side (every facet of such a hull is one of these).
class Shaft {
  public:
    /// False when the hull is flat (coplanar or degenerate polygons: nothing can lie between them).
    bool build(std::span<const Point3> a, std::span<const Point3> b);
    /// Whether a convex polygon reaches into the hull's interior by more than the tolerance.
    bool reaches(std::span<const Point3> polygon) const;
    /// Whether an axis-aligned box is certainly outside the hull.
    bool excludes_box(const Point3 &lo, const Point3 &hi) const;
    double tolerance() const { return tolerance_; }
    /// The hull grown by `margin` on every side, with no tolerance: every polygon that reaches
    /// into a hull that this one's, grown by margin, holds (by more than its tolerance), reaches
    /// into it. (The facets of a hull are found within its tolerance, so a margin of twice that
    /// covers a hull of points inside this one's.)
    Shaft widened(double margin) const;

  private:
    std::array<Plane, 64> planes_;
    int count_ = 0;
    Point3 lo_{0.0}, hi_{0.0};
    double tolerance_ = 0;
};

/// A bounding-volume hierarchy over polygons' boxes (median splits, up to 4 per leaf).
class PolygonBvh {
  public:
    PolygonBvh() = default;
    /// Over the polygons k with include[k] (all of them when `include` is empty).
    explicit PolygonBvh(const std::vector<std::array<Point3, 4>> &corners, const std::vector<int> &count,
                        const std::vector<std::uint8_t> &include = {});
    /// Appends the polygons (but skip_a, skip_b) that reach into the shaft, in increasing order.
    void collect(const Shaft &shaft, std::uint32_t skip_a, std::uint32_t skip_b, std::vector<std::uint32_t> &out) const;
    /// Whether some corner of the polygons lies more than `offset` in front of the plane
    /// (h.side > offset); the boxes that lie wholly at most that far are skipped.
    bool reaches_beyond(const Plane &h, double offset) const;

  private:
    struct Node {
        Point3 lo, hi;
        std::uint32_t first, count;  // leaf: items [first, first + count); inner: count = 0, children first, first + 1
    };
    /// Depth first over the nodes that skip(node) keeps, visit(item) on each item of their
    /// leaves; stops at once where visit returns true. Returns whether it stopped.
    template <class Skip, class Visit>
    bool traverse(Skip skip, Visit visit) const;
    std::vector<Node> nodes_;
    std::vector<std::uint32_t> items_;
    std::vector<std::array<Point3, 4>> corners_;
    std::vector<int> count_;
};

}  // namespace lambert::formfactor
