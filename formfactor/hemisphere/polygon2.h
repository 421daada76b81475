// Internal to formfactor/hemisphere/: convex polygons in the projection plane (the plane at unit
// height above the point a view is taken from, hemisphere/view.h), and the operations the
// visibility tree cuts them with. Each edge carries a tag: the edge of the projected source
// polygon it lies on, or −1 for a piece of a tree line. Pure functions of their arguments.
#pragma once

#include "core/math.h"

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

namespace lambert::formfactor::hemisphere {

/// The line a u + b v + c = 0, (a, b) a unit vector; its inside is where side() > 0.
struct Line {
    double a = 0, b = 0, c = 0;
    double side(const Point2 &p) const { return a * p.x + b * p.y + c; }
};

/// The line through p and q (p ≠ q), its inside on the left of p → q.
Line line_through(const Point2 &p, const Point2 &q);

/// A convex polygon of at most kCorners corners; tag[k]: the source edge that edge k → k+1 lies
/// on, −1 a tree line.
struct Polygon2 {
    static constexpr int kCorners = 64;
    Polygon2() {}  // the corners left uninitialised: only the first n are ever read
    int n = 0;
    std::array<Point2, kCorners> v;
    std::array<int, kCorners> tag;
    /// Appends a corner; throws std::length_error beyond kCorners.
    void push(const Point2 &p, int t);
};

/// Copies the n corners and tags that are in use.
void copy(const Polygon2 &from, Polygon2 &to);

/// A bounding box by its centre and half extent.
struct Box {
    Point2 centre{0.0}, half{0.0};
    /// 1: all of it beyond eps in front of the line, −1: beyond eps behind, 0: neither.
    int side(const Line &l, double eps) const {
        const double c = l.side(centre), r = std::abs(l.a) * half.x + std::abs(l.b) * half.y;
        return c - r > eps ? 1 : (c + r < -eps ? -1 : 0);
    }
};

/// A bounding box by its corners (empty: lo > hi).
struct Extent {
    Point2 lo{std::numeric_limits<double>::infinity()}, hi{-std::numeric_limits<double>::infinity()};
    bool misses(const Box &b) const {
        return b.centre.x + b.half.x < lo.x || b.centre.x - b.half.x > hi.x || b.centre.y + b.half.y < lo.y || b.centre.y - b.half.y > hi.y;
    }
    bool misses(const Extent &e) const { return e.hi.x < lo.x || e.lo.x > hi.x || e.hi.y < lo.y || e.lo.y > hi.y; }
};
Extent extent_of(const Point2 *p, int n);

/// The signed area, fanned from the first corner: with absolute coordinates, far out near
/// the horizon, the products would cancel to nothing. Positive for counter-clockwise corners.
template <class P>
double signed_area(const P &p) {
    double a = 0;
    for (int k = 1; k + 1 < p.n; ++k) {
        const Vector2 u = p.v[k] - p.v[0], w = p.v[k + 1] - p.v[0];
        a += u.x * w.y - u.y * w.x;
    }
    return 0.5 * a;
}

/// A fragment too thin to matter: rounding's slivers along an edge, narrower than a relative
/// 1e-12 of their distance from the origin (their corners' coordinates' size; a thin wedge
/// reaching in from the horizon is measured where it is nearest).
bool sliver(const Polygon2 &p);

/// How near a line a corner of the polygon counts as on it: a relative 1e-12 of its coordinates.
double tolerance(const Polygon2 &p);

/// What split() saw of a cut: the chord along the line, each part's farthest corner from it.
struct Cut {
    Point2 a{0.0}, b{0.0};
    Point2 front{0.0}, back{0.0};
};

/// Splits a convex polygon by a line: front side(p) ≥ 0, back ≤ 0; corners within eps of the
/// line (tolerance(p)) go to both. Edges keep their tags; new edges along the line get
/// `line_tag`. Returns 1 (all in front) or −1 (all behind) without writing the parts, 0 when it
/// cut (and then fills `cut` if given).
int split(const Polygon2 &p, double eps, const Line &line, int line_tag, Polygon2 &front, Polygon2 &back, Cut *cut = nullptr);

/// Whether a part of a cut is certainly no sliver, from the cut alone: the part holds the
/// triangle of the chord and its farthest corner (Cut::front or Cut::back), whose area is
/// compared with the greatest threshold that sliver() can set for any part of the fragment
/// (box its bounding box). False says nothing: sliver() must decide.
bool surely_solid(const Cut &cut, const Point2 &corner, const Box &box);

/// Whether p lies in the counter-clockwise convex polygon q (its edges included).
bool inside(const Polygon2 &q, const Point2 &p);

/// The contour integral over a convex polygon in the plane at unit height (counter-clockwise):
/// F from the origin, normal (0, 0, 1), to it (analytic.h's contour formula with a_k = (u, v, 1)).
double contour(const Point2 *p, std::size_t n);

}  // namespace lambert::formfactor::hemisphere
