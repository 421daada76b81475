// The `hemisphere` estimator: whole rows of F at once, with visibility exact at every
// quadrature point.
//
//   F_ij = 1/A_i ∫_{A_i} f_j(x) dA_x,  f_j(x) = F(x → the part of A_j that x sees),
//
// where f(x) = (f_j(x))_j comes from one hidden-surface removal from x (HemisphereView,
// hemisphere.h): every patch's visible part is known exactly, so the inner integrals of a whole
// row cost one tree instead of one shaft per pair. The outer integral is adaptive over A_i in
// two phases, with one rule: each region carries its 2 × 2 Gauss rule (coarse) and the sum of
// its four children's (fine), and entry j's error estimate is E_j = Σ over the regions of
// |fine_j − coarse_j| (the coarse rule's error: the usual conservative estimate for the fine
// value returned).
//  1. Views, in two levels over the row's pieces of patch i (the whole patch, or its pieces cut
//     along the planes of blockers standing on it: a box resting across a floor patch hides all
//     of A_j from the points under it and maybe little from those beside it, a jump no rule
//     resolves). The first level gives every entry: each piece's own rule and its quarters'
//     (20 points per piece) over everything the views hold. The second splits each piece once
//     for the entries that need it (64 points per piece), with views that hold only those
//     entries and the blockers in their shafts: an entry whose estimate exceeds the tolerance
//     (absolute, per entry); one less than patch i's size away (f_j is then near-singular at
//     the first level's scale: a cabinet face's patch 0.02 from a floor patch's corner came out
//     7.6e-5 off with an estimate of 3.3e-5); and one with sharp shadows (an occluder in its
//     shaft so near patch i, compared with A_j, that its shadow's edge on patch i is narrower
//     than half the patch; a floor patch 0.1 from a cabinet, seeing the ceiling past it: 6e-5
//     off, estimate 6.7e-6). Where the second level's trees would hold most of what the
//     first's do (a grid of cubes, where most entries have sharp shadows; rows where most of
//     what patch i faces can block), every entry takes it in the first level's trees. The
//     entries that take it whatever their estimates (near, sharp, a contact or a kink) take it
//     also where no point of the first level saw them (light can fall between every point as
//     shadows can), unless one convex solid hides them from all of patch i. A view costs
//     ~0.5 µs per patch it sends down its tree (blockers joined into faces go in whole, and a
//     level's views send down only the entries it wants), and elsewhere most entries of a row
//     need neither: their 20 points per piece cost a quarter of the 80 that every entry once
//     took.
//  2. Entries alone: each j whose E_j still exceeds the tolerance goes on from its cells by
//     itself (refine_entry), its f_j computed by Receiver (receiver.h: the occluders in the
//     region's shaft to A_j, clipped and subtracted) instead of by views: a few µs per point,
//     where a view costs milliseconds, and the entries left are a few percent of the row.
//     The region that contributes most to E_j is split until E_j is within the tolerance or
//     the region budget is spent.
// A shadow can still fall between all of a cell's points: the rules then agree on the
// unoccluded value. Where a cell's shaft to A_j holds occluders and none of its points saw a
// shadow on A_j (the views' rule equals the unoccluded one, or Receiver saw none), the cell's
// error estimate is its whole value (the entry lies between 0 and it); this sends such entries
// on, and keeps phase 2 splitting until the shadow is found or the shafts are clear. An entry
// that touches an edge or chord of patch i along part of it is refined alone afresh over pieces
// of its own, cut also where the contact ends. One whose plane cuts patch i (f_j has a kink along
// the cut) but not along one of the row's cuts has the cells that the plane cuts bounded instead
// (kink_bound: between 0 and its unoccluded factor there), and is refined alone afresh, over the
// part of patch i in front of it, where that bound exceeds the tolerance. Where most of what patch i faces
// cannot block (PatchGeometry::blocks), the entries whose shafts hold no blocker take the
// contour formula directly and the trees hold only the rest (choose_views): those at least
// patch i's size away whose 2 × 2 and 3 × 3 Gauss rules agree within 1e-9 (and a hundredth of
// the tolerance) are integrated alone by the latter, the others at each point of the views.
// No random numbers.
#include "formfactor/hemisphere.h"

#include "core/interrupt.h"
#include "formfactor/analytic.h"
#include "formfactor/quadrature.h"
#include "formfactor/receiver.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

namespace lambert::formfactor {

namespace {

// Tolerances: one policy, two scales.
// - kSceneEps, lengths against the scene's size (its bounding-box diagonal): whether a point
//   lies on a plane, a segment touches a polygon, two chords coincide. 1e-9 is ten million times
//   a double's rounding of coordinates, and far below any feature a scene models. kLift, the
//   clip's height above patch i's plane, is the same length.
// - kRelEps, a quantity against its own scale: an area against its polygon's size, a corner's
//   distance from a line against its coordinates, a piece's area against the patch's. 1e-12 is a
//   thousand times the rounding of such computations.
// - kSameDirection: unit normals whose dot product exceeds it are one plane's (about 4.5e-5 rad).
// None of the tests these decide is an exact predicate: what lies within the tolerance counts
// as on the plane or line, a case the callers handle on its own, so rounding can move a decision
// only within the tolerance.
constexpr double kSceneEps = 1e-9, kRelEps = 1e-12, kSameDirection = 1 - 1e-9;
constexpr double kLift = kSceneEps;  // clip height above the emitter's plane, relative to the scene's size
constexpr double kProbeMargin = 1e-9;  // a probe inside a projected polygon by more than this, relative
constexpr double kValueMargin = 1e-9;  // a child rule's value below its parent's share by more than this, relative
// An entry's shadows are sharp (RowIntegrator::sharp_shadows) where their edges' penumbrae on
// patch i are narrower than this share of its size, twice the first level's point spacing: a
// narrower penumbra can fall between the first level's points, which then agree on a wrong
// value (docs/benchmarks.md has what a quarter and a half cost and caught on the office).
constexpr double kSharp = 0.5;
constexpr int kMaxRegions = 1024;  // regions of each entry refined alone
// Far clear entries (integrate_far): |Q3 − Q2| at most a hundredth of the tolerance and at most
// 1e-9. The far entries' errors are not redistributed (their rule's error is not the views'), so
// the absolute bound keeps the row sums exact to about 1e-9 whatever the tolerance.
constexpr double kFarShare = 1e-2, kFarAgreement = 1e-9;

template <class P>
double signed_area(const P &p) {
    // Fanned from the first corner: with absolute coordinates, far out near the horizon, the
    // products would cancel to nothing.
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
template <class P>
bool sliver(const P &p) {
    if (p.n < 3) return true;
    Point2 lo = p.v[0], hi = p.v[0];
    double r2 = glm::dot(p.v[0], p.v[0]);
    for (int k = 1; k < p.n; ++k) lo = glm::min(lo, p.v[k]), hi = glm::max(hi, p.v[k]), r2 = std::min(r2, glm::dot(p.v[k], p.v[k]));
    const double diagonal = glm::length(hi - lo);
    return 2 * std::abs(signed_area(p)) <= kRelEps * diagonal * (1 + std::sqrt(r2));
}

/// The contour integral over a convex polygon in the plane at unit height (counter-clockwise):
/// F from the origin, normal (0, 0, 1), to it (analytic.h's contour formula with a_k = (u, v, 1)).
double contour(const Point2 *p, std::size_t n) {
    double sum = 0;
    for (std::size_t k = 0, l = n - 1; k < n; l = k++) {
        const Vector3 a(p[l], 1.0), b(p[k], 1.0);
        const Vector3 c = glm::cross(a, b);
        const double s = glm::length(c);
        if (s <= 0) continue;
        sum += std::atan2(s, glm::dot(a, b)) * c.z / s;
    }
    return sum / (2 * std::numbers::pi);
}

/// Whether the plane has corners of the polygon more than eps on both sides.
bool cuts(const Plane &h, std::span<const Point3> polygon, double eps) {
    bool ahead = false, behind = false;
    for (const Point3 &p : polygon) ahead |= h.side(p) > eps, behind |= h.side(p) < -eps;
    return ahead && behind;
}

double segment_distance(const Point3 &p, const Point3 &a, const Point3 &b) {
    const Vector3 d = b - a;
    const double dd = glm::dot(d, d);
    const double t = dd > 0 ? std::clamp(glm::dot(p - a, d) / dd, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * d));
}

/// The distance between segment [a, b] and a convex polygon in the same plane (normal n, corners
/// counter-clockwise about it): 0 where they meet (the segment clipped to the polygon's edges,
/// Cyrus–Beck), else the least corner-to-segment distance.
double segment_polygon_distance(const Point3 &a, const Point3 &b, std::span<const Point3> polygon, const Normal3 &n) {
    double t0 = 0, t1 = 1;
    for (std::size_t k = 0, l = polygon.size() - 1; k < polygon.size(); l = k++) {
        const Vector3 inward = glm::cross(n, polygon[k] - polygon[l]);
        const double sa = glm::dot(inward, a - polygon[l]), sb = glm::dot(inward, b - polygon[l]);
        if (sa < 0 && sb < 0) t0 = 2, t1 = -1;
        else if (sa < 0) t0 = std::max(t0, sa / (sa - sb));
        else if (sb < 0) t1 = std::min(t1, sa / (sa - sb));
    }
    if (t0 <= t1) return 0;
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0, l = polygon.size() - 1; k < polygon.size(); l = k++)
        d = std::min({d, segment_distance(polygon[k], a, b), segment_distance(a, polygon[l], polygon[k]), segment_distance(b, polygon[l], polygon[k])});
    return d;
}

}  // namespace

HemisphereView::Line HemisphereView::line_through(const Point2 &p, const Point2 &q) {
    const Vector2 d = q - p;
    const double len = glm::length(d);
    Line l{-d.y / len, d.x / len, 0};
    l.c = -(l.a * p.x + l.b * p.y);
    return l;
}

void HemisphereView::Poly::push(const Point2 &p, int t) {
    if (n == kCorners) throw std::length_error("hemisphere: a visible fragment of more than 64 corners");
    v[n] = p, tag[n++] = t;
}

/// How near a line a corner of the polygon counts as on it: a relative 1e-12 of its coordinates.
double HemisphereView::tolerance(const Poly &p) {
    double scale = 1;
    for (int k = 0; k < p.n; ++k) scale = std::max(scale, std::abs(p.v[k].x) + std::abs(p.v[k].y));
    return kRelEps * scale;
}

/// Splits a convex polygon by a line: front side(p) ≥ 0, back ≤ 0; corners within eps of the
/// line (tolerance(p)) go to both. Edges keep their tags (the source edge they lie on); new edges
/// along the line get `line_tag`. Returns 1 (all in front) or −1 (all behind) without writing
/// the parts, 0 when it cut.
int HemisphereView::split(const Poly &p, double eps, const Line &line, int line_tag, Poly &front, Poly &back, Cut *cut) {
    front.n = back.n = 0;
    std::array<double, kCorners> s;
    std::array<int, kCorners> c;
    bool any_front = false, any_back = false;
    for (int k = 0; k < p.n; ++k) {
        s[k] = line.side(p.v[k]);
        c[k] = s[k] > eps ? 1 : (s[k] < -eps ? -1 : 0);
        any_front |= c[k] > 0, any_back |= c[k] < 0;
    }
    if (!any_back) return 1;
    if (!any_front) return -1;
    int chord = 0;  // chord points found
    std::array<Point2, 2> chord_points{Point2(0.0), Point2(0.0)};
    for (int k = 0; k < p.n; ++k) {
        const int m = k + 1 == p.n ? 0 : k + 1;
        const int cp = c[k], cq = c[m], t = p.tag[k];
        if (cp > 0) {
            front.push(p.v[k], t);
            if (cq < 0) {
                const Point2 x = p.v[k] + (s[k] / (s[k] - s[m])) * (p.v[m] - p.v[k]);
                front.push(x, line_tag), back.push(x, t);
                if (chord < 2) chord_points[chord++] = x;
            }
        } else if (cp < 0) {
            back.push(p.v[k], t);
            if (cq > 0) {
                const Point2 x = p.v[k] + (s[k] / (s[k] - s[m])) * (p.v[m] - p.v[k]);
                back.push(x, line_tag), front.push(x, t);
                if (chord < 2) chord_points[chord++] = x;
            }
        } else {  // on the line: a corner of both
            front.push(p.v[k], cq < 0 ? line_tag : t);
            back.push(p.v[k], cq > 0 ? line_tag : t);
            if (chord < 2) chord_points[chord++] = p.v[k];
        }
    }
    if (cut) {
        cut->a = chord_points[0], cut->b = chord < 2 ? chord_points[0] : chord_points[1];
        int f = 0, b = 0;
        for (int k = 1; k < p.n; ++k) f = s[k] > s[f] ? k : f, b = s[k] < s[b] ? k : b;
        cut->front = p.v[f], cut->back = p.v[b];
    }
    return 0;
}

bool HemisphereView::surely_solid(const Cut &cut, const Point2 &corner, const Box &box) {
    // The part is convex and holds the chord's ends and the corner. sliver() compares its doubled
    // area with kRelEps · diagonal · (1 + distance from the origin), both at most the fragment's
    // box's (2 |half| and |centre| + |half|, by their 1-norms); twice that, against rounding.
    const double diagonal = 2 * (box.half.x + box.half.y);
    const double radius = std::abs(box.centre.x) + std::abs(box.centre.y) + box.half.x + box.half.y;
    const Vector2 u = cut.b - cut.a, w = corner - cut.a;
    return std::abs(u.x * w.y - u.y * w.x) > 2 * kRelEps * diagonal * (1 + radius);
}

void HemisphereView::copy(const Poly &from, Poly &to) {
    to.n = from.n;
    std::copy(from.v.begin(), from.v.begin() + from.n, to.v.begin());
    std::copy(from.tag.begin(), from.tag.begin() + from.n, to.tag.begin());
}

HemisphereView::HemisphereView(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const std::vector<std::uint8_t> *include,
                               std::pair<std::uint32_t, std::uint32_t> lumped)
    : mesh_(mesh), lumped_(lumped), cull_shells_(include == nullptr) {
    if (lumped.first < lumped.second && include) throw std::logic_error("HemisphereView: lumped patches need every blocker in the view");
    const Patch &pi = mesh.patches[i];
    origin_ = pi.centroid;
    n_ = pi.normal;
    const auto c = g.polygon(i);
    t_ = glm::normalize(c[1] - c[0]);
    b_ = glm::cross(n_, t_);
    const double lift = lift_ = kLift * g.scene_diagonal;
    auto to_local = [&](const Point3 &p) {
        const Vector3 d = p - origin_;
        return Point3(glm::dot(d, t_), glm::dot(d, b_), glm::dot(d, n_));
    };
    // The part of a polygon (in plane n · p = d) above the lift, in i's frame; false if none.
    auto clipped = [&](std::span<const Point3> poly, const Normal3 &nk, Source &s) {
        s.count = 0;
        std::array<Point3, PatchGeometry::kMaxFaceCorners> local;
        bool any = false;
        for (std::size_t m = 0; m < poly.size(); ++m) {
            local[m] = to_local(poly[m]);
            any |= local[m].z > lift;
        }
        if (!any) return false;
        // Clip to height > lift (Sutherland–Hodgman on the third coordinate).
        const std::size_t n = poly.size();
        for (std::size_t m = 0; m < n; ++m) {
            const Point3 &p = local[(m + n - 1) % n], &q = local[m];
            const double sp = p.z - lift, sq = q.z - lift;
            if ((sp > 0) != (sq > 0)) s.q[s.count++] = p + (sp / (sp - sq)) * (q - p);
            if (sq > 0) s.q[s.count++] = q;
        }
        if (s.count < 3) return false;
        s.n = {glm::dot(nk, t_), glm::dot(nk, b_), glm::dot(nk, n_)};
        s.d = glm::dot(nk, poly[0] - origin_);
        s.low = s.high = s.q[0].z;
        for (int m = 1; m < s.count; ++m) s.low = std::min(s.low, s.q[m].z), s.high = std::max(s.high, s.q[m].z);
        return true;
    };
    // Faces (PatchGeometry::face) go in as one polygon each, where any of their patches is in the
    // view, and so do solids (PatchGeometry::solid_corners) other than patch i's own, as their
    // outlines from points outside them (from a point inside or on one, its patches or faces go
    // in). Their patches (members_) are then clipped to the leaves that hold them (view()).
    std::vector<std::vector<Source>> members(g.face_patches.size());
    std::vector<std::uint8_t> face_in(g.face_patches.size(), 0);
    std::vector<std::vector<Source>> solid_members(g.shell_outward.size());
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k) {
        if (k == i || (include && !(*include)[k])) continue;
        if (k >= lumped.first && k < lumped.second) {
            if (g.blocks[k]) throw std::logic_error("HemisphereView: a lumped patch can block");
            continue;
        }
        Source s{};
        s.patch = k;
        s.shell = g.shell[k];
        if (!clipped(g.polygon(k), mesh.patches[k].normal, s)) continue;
        ++patches_;
        if (s.shell >= 0 && s.shell != g.shell[i] && !g.solid_corners[s.shell].empty()) solid_members[s.shell].push_back(s);
        const int f = g.blocks[k] ? g.face[k] : -1;
        if (f >= 0) {
            face_in[f] = 1;
            members[f].push_back(s);
            continue;
        }
        s.order = glm::length(mesh.patches[k].centroid - origin_) - 0.5 * g.diameter[k];
        sources_.push_back(s);
    }
    for (std::size_t f = 0; f < face_in.size(); ++f) {
        if (!face_in[f]) continue;
        const std::uint32_t first = g.face_patches[f][0];
        Source s{};
        s.kind = Source::Kind::face;
        s.shell = g.shell[first];
        const std::vector<Point3> &poly = g.face_polygon[f];
        if (!clipped(poly, mesh.patches[first].normal, s)) continue;
        Point3 centre(0.0);
        for (const Point3 &p : poly) centre += p / double(poly.size());
        double radius = 0;
        for (const Point3 &p : poly) radius = std::max(radius, glm::length(p - centre));
        s.order = glm::length(centre - origin_) - radius;
        s.face = static_cast<int>(f);
        sources_.push_back(s);
    }
    // A solid's corners above the lift: its own, and where its edges (two corners on two of
    // its planes) cross the lift.
    solid_of_shell_.assign(g.shell_outward.size(), -1);
    std::vector<std::vector<Source>> solid_parts;
    for (std::size_t shell = 0; shell < solid_members.size(); ++shell) {
        if (solid_members[shell].empty()) continue;
        const std::vector<Point3> &corners = g.solid_corners[shell];
        const std::vector<std::uint64_t> &masks = g.solid_corner_planes[shell];
        std::array<Point3, PatchGeometry::kMaxSolidCorners> local;
        for (std::size_t m = 0; m < corners.size(); ++m) local[m] = to_local(corners[m]);
        Source s{};
        s.kind = Source::Kind::solid;
        s.shell = -1;
        s.solid = static_cast<int>(solids_.size());
        s.d = 1;  // e_: set per view
        bool fits = true;
        auto add = [&](const Point3 &p) {
            if (s.count == kSourceCorners) fits = false;
            else s.q[s.count++] = p;
        };
        for (std::size_t a = 0; a < corners.size(); ++a) {
            if (local[a].z > lift) add(local[a]);
            for (std::size_t b = a + 1; b < corners.size(); ++b)
                if (std::popcount(masks[a] & masks[b]) >= 2 && (local[a].z > lift) != (local[b].z > lift))
                    add(local[a] + ((local[a].z - lift) / (local[a].z - local[b].z)) * (local[b] - local[a]));
        }
        if (!fits || s.count < 4) continue;
        Point3 centre(0.0);
        s.low = s.high = s.q[0].z;
        for (int m = 0; m < s.count; ++m) centre += s.q[m] / double(s.count), s.low = std::min(s.low, s.q[m].z), s.high = std::max(s.high, s.q[m].z);
        double radius = 0;
        for (int m = 0; m < s.count; ++m) radius = std::max(radius, glm::length(s.q[m] - centre));
        s.order = glm::length(Vector3(centre)) - radius;
        const Solid solid{static_cast<int>(solid_planes_.size()), static_cast<int>(g.shell_planes[shell].size())};
        for (const Plane &h : g.shell_planes[shell])
            solid_planes_.push_back({{glm::dot(h.n, t_), glm::dot(h.n, b_), glm::dot(h.n, n_)}, h.d - glm::dot(h.n, Vector3(origin_))});
        solid_of_shell_[shell] = s.solid;
        solids_.push_back(solid);
        solid_parts.push_back(std::move(solid_members[shell]));
        sources_.push_back(s);
    }
    // Nearer first: the near polygons split the plane first and hide most of the rest at once.
    std::sort(sources_.begin(), sources_.end(), [](const Source &a, const Source &b) {
        if (a.order != b.order) return a.order < b.order;
        if (a.kind != b.kind) return a.kind < b.kind;
        if (a.patch != b.patch) return a.patch < b.patch;
        return a.face < b.face || (a.face == b.face && a.solid < b.solid);
    });
    members_of_.assign(sources_.size(), {0, 0});
    for (std::size_t k = 0; k < sources_.size(); ++k) {
        if (!sources_[k].group()) continue;
        if (sources_[k].solid >= 0) solids_[sources_[k].solid].source = static_cast<int>(k);
        const std::vector<Source> &m = sources_[k].solid >= 0 ? solid_parts[sources_[k].solid] : members[sources_[k].face];
        members_of_[k] = {static_cast<int>(members_.size()), static_cast<int>(m.size())};
        members_.insert(members_.end(), m.begin(), m.end());
    }
    // Which edges of the members can cut a leaf of their face or solid (view()): those inside
    // its projection. An edge on a face's boundary cannot; nor can an edge that a solid's member
    // shares with another of the solid's planes where x does not see that plane's front (the
    // edge is on the outline then).
    const double eps = kLift * g.scene_diagonal;
    member_edges_.assign(members_.size(), {});
    for (std::size_t k = 0; k < sources_.size(); ++k) {
        const Source &s = sources_[k];
        if (!s.group()) continue;
        const auto [first, count] = members_of_[k];
        for (int m = first; m < first + count; ++m) {
            const Source &member = members_[static_cast<std::size_t>(m)];
            std::array<int, kSourceCorners> &across = member_edges_[static_cast<std::size_t>(m)];
            across.fill(kCuts);
            for (int e = 0; e < member.count; ++e) {
                const Point3 &a = member.q[e], &b = member.q[e + 1 == member.count ? 0 : e + 1];
                if (s.solid < 0) {  // on an edge of the face's polygon (clipped as the member is)?
                    for (int f = 0; f < s.count && across[e] == kCuts; ++f) {
                        const Point3 &p = s.q[f], &q = s.q[f + 1 == s.count ? 0 : f + 1];
                        const double length = glm::length(q - p);
                        if (!(length > 0)) continue;
                        const Vector3 d = (q - p) / length;
                        auto off = [&](const Point3 &r) { return glm::length(glm::cross(r - p, d)); };
                        if (off(a) <= eps && off(b) <= eps) across[e] = kBoundary;
                    }
                    continue;
                }
                const Solid &solid = solids_[static_cast<std::size_t>(s.solid)];
                for (int h = solid.planes; h < solid.planes + solid.plane_count && across[e] == kCuts; ++h) {
                    const LocalPlane &plane = solid_planes_[static_cast<std::size_t>(h)];
                    if (glm::dot(plane.n, member.n) > kSameDirection) continue;  // the member's own plane
                    if (std::abs(glm::dot(plane.n, a) - plane.d) <= eps && std::abs(glm::dot(plane.n, b) - plane.d) <= eps) across[e] = h;
                }
            }
        }
    }
    plane_front_.assign(solid_planes_.size(), 0);
    e_.resize(sources_.size());
    lines_.resize(sources_.size());
    visible_.assign(sources_.size(), 0);
    intact_.assign(sources_.size(), 0);
    outline_.assign(solids_.size(), 0);
    front_of_.assign(solids_.size(), {0, 0});
    for (int k = 0; k < static_cast<int>(sources_.size()); ++k) {
        const Source &s = sources_[k];
        (s.group() || g.blocks[s.patch] ? sequence_ : hull_).push_back(k);
    }
    sum_.assign(mesh.radiating_patches, 0.0);
    counted_.assign(mesh.radiating_patches, 0);
    // The shells whose boxes keep clear of patch i's: patch i, being connected, lies on one side.
    outward_ = g.shell_outward;
    const std::size_t shells = outward_.size();
    cull_.assign(shells, 0);
    decided_.assign(shells, 0);
    settled_.resize(shells), nearest_.resize(shells), facing_.resize(shells), unsure_.resize(shells);
    Point3 ilo = c[0], ihi = c[0];
    for (const Point3 &p : c) ilo = glm::min(ilo, p), ihi = glm::max(ihi, p);
    apart_.resize(shells);
    for (std::size_t s = 0; s < shells; ++s)
        apart_[s] = glm::any(glm::lessThan(g.shell_hi[s] + lift, ilo)) || glm::any(glm::lessThan(ihi + lift, g.shell_lo[s]));
    // A shell none of whose patches goes in the tree (a room's walls, which cannot block) needs
    // no side: its back faces are left out by the test for what cannot block, or never seen.
    std::vector<std::uint8_t> inserted(shells, 0);
    for (const int k : sequence_)
        if (sources_[k].shell >= 0) inserted[static_cast<std::size_t>(sources_[k].shell)] = 1;
    for (std::size_t s = 0; s < shells; ++s)
        if (!inserted[s]) decided_[s] = 1;
}

// A shell's back faces are hidden from every point on the side its normals face: a ray from
// there that meets the back of a face has crossed the shell before, at the front of one.
// Which side x is on is decided by the first face of the shell that a ray from x meets (its
// front: the side the normals face; none: the unbounded side), for a ray in a direction that
// meets no edge of the shell. A shell stays uncut when three directions do not settle it.
void HemisphereView::find_hidden_shells() {
    if (outward_.empty()) return;
    constexpr std::array<Point2, 3> kProbes{Point2{0.1234567, 0.0576543}, Point2{-0.0711213, 0.1597531}, Point2{0.0412311, -0.1129873}};
    std::vector<std::uint8_t> &settled = settled_;
    settled = decided_;  // shells apart from patch i: one side for all of it, found at its first point
    for (std::size_t c = 0; c < cull_.size(); ++c)
        if (!settled[c]) cull_[c] = 0;
    for (std::size_t c = 0; c < cull_.size(); ++c) settled[c] |= in_outline(static_cast<int>(c));  // its patches are not inserted
    std::vector<double> &nearest = nearest_;
    std::vector<int> &facing = facing_;  // −1 none met, 0 a back face, 1 a front face
    std::vector<std::uint8_t> &unsure = unsure_;
    for (const Point2 &p : kProbes) {
        if (std::all_of(settled.begin(), settled.end(), [](std::uint8_t s) { return s != 0; })) break;
        std::fill(nearest.begin(), nearest.end(), std::numeric_limits<double>::infinity());
        std::fill(facing.begin(), facing.end(), -1);
        std::fill(unsure.begin(), unsure.end(), 0);
        for (std::size_t k = 0; k < sources_.size(); ++k) {
            const Source &s = sources_[k];
            if (s.shell < 0 || settled[s.shell]) continue;
            // Is p inside the projected polygon, by more than a relative 1e-9?
            int positive = 0, negative = 0;
            for (int m = 0; m < s.count; ++m) {
                const Point3 &a3 = s.q[m], &b3 = s.q[m + 1 == s.count ? 0 : m + 1];
                const Point2 a = projection(a3), b = projection(b3);
                const Vector2 e = b - a;
                const double len = glm::length(e), cross = e.x * (p.y - a.y) - e.y * (p.x - a.x);
                if (std::abs(cross) <= kProbeMargin * len * (1 + glm::length(p) + glm::length(a))) ++positive, ++negative;
                else if (cross > 0) ++positive;
                else ++negative;
            }
            if (positive < s.count && negative < s.count) continue;  // p is outside
            if (positive + negative > s.count) {  // on an edge
                unsure[s.shell] = 1;
                continue;
            }
            const double h = depth(static_cast<int>(k), p);
            if (h < nearest[s.shell]) nearest[s.shell] = h, facing[s.shell] = e_[k] < 0 ? 1 : 0;
        }
        for (std::size_t c = 0; c < outward_.size(); ++c) {
            if (settled[c] || unsure[c]) continue;
            settled[c] = 1;
            cull_[c] = facing[c] < 0 ? outward_[c] : static_cast<std::uint8_t>(facing[c]);
            decided_[c] = apart_[c];
        }
    }
}

double HemisphereView::depth(int source, const Point2 &p) const {
    // The ray x + s (u, v, 1) meets n · q = d at s = (d − n · x) / (n · (u, v, 1)), at height s
    // above i's plane; clamped to the polygon's heights against rounding where it is seen edge-on.
    const Source &s = sources_[source];
    if (s.solid >= 0) {
        // Where the ray enters the solid: the farthest of its front planes along it (a ray that
        // meets one only behind x, or runs along it, misses the solid: rounding at the outline).
        double h = s.low;
        const auto [first, count] = front_of_[s.solid];
        for (int m = first; m < first + count; ++m) {
            const auto &[n, e] = front_[m];
            const double along = n.x * p.x + n.y * p.y + n.z;
            if (along < 0) h = std::max(h, e / along);
        }
        return std::min(h, s.high);
    }
    const double along = s.n.x * p.x + s.n.y * p.y + s.n.z;
    if (along == 0) return s.high;  // a ray in the plane: no nearer than anything else on it
    const double h = e_[source] / along;
    return h >= s.low ? std::min(h, s.high) : s.low;
}

// Over a convex fragment of a plane, 1 / height is affine in (u, v): the extremes are at corners.
// A solid's height is the greatest of its front planes', a convex function: its greatest is at a
// corner too.
double HemisphereView::highest(int source, const Point2 *p, std::size_t n) const {
    double h = 0;
    for (std::size_t k = 0; k < n; ++k) h = std::max(h, depth(source, p[k]));
    return h;
}

inline HemisphereView::Shape HemisphereView::measure(int source, const Poly &p, bool heights) const {
    double lx = p.v[0].x, ly = p.v[0].y, hx = lx, hy = ly;
    double scale = 1, low = std::numeric_limits<double>::infinity();
    const Source &s = sources_[source];
    for (int k = 0; k < p.n; ++k) {
        const double u = p.v[k].x, v = p.v[k].y;
        lx = std::min(lx, u), hx = std::max(hx, u), ly = std::min(ly, v), hy = std::max(hy, v);
        scale = std::max(scale, std::abs(u) + std::abs(v));
    }
    const Point2 lo(lx, ly), hi(hx, hy);
    if (heights && s.solid < 0)
        for (int k = 0; k < p.n; ++k) low = std::min(low, depth(source, p.v[k]));
    if (heights && s.solid >= 0) {
        // A solid's least height over a fragment is not at a corner (a box's corner pointing at
        // x), but it is at least each front plane's least, which is: the greatest of those.
        // (A plane's height e / along, with e < 0, is least where along is most negative; over
        // the fragment's bounding box, where along < 0 all over it, along is affine and its
        // least, at a corner of the box, bounds the fragment's.)
        low = s.low;
        const auto [first, count] = front_of_[s.solid];
        for (int m = first; m < first + count; ++m) {
            const auto &[n, e] = front_[m];
            const double centre = n.x * 0.5 * (lx + hx) + n.y * 0.5 * (ly + hy) + n.z;
            const double reach = std::abs(n.x) * 0.5 * (hx - lx) + std::abs(n.y) * 0.5 * (hy - ly);
            if (centre + reach < 0) low = std::max(low, e / (centre - reach));
        }
        low = std::min(low, s.high);
    }
    return {{0.5 * (lo + hi), 0.5 * (hi - lo)}, kRelEps * scale, low};
}

int HemisphereView::new_leaf(int label, const Poly *polygon, int parent) {
    Node leaf;
    leaf.label = label;
    leaf.parent = parent;
    if (label >= 0) {
        leaf.first = static_cast<std::uint32_t>(cells_.size());
        leaf.count = static_cast<std::uint32_t>(polygon->n);
        cells_.insert(cells_.end(), polygon->v.begin(), polygon->v.begin() + polygon->n);
        leaf.top = highest(label, polygon->v.data(), polygon->n);
    }
    nodes_.push_back(leaf);
    extent_.push_back(label >= 0 ? extent_of(polygon->v.data(), polygon->n) : Extent{});
    return static_cast<int>(nodes_.size()) - 1;
}

void HemisphereView::view(const Point3 &x, std::vector<std::pair<std::uint32_t, double>> &out, const std::vector<std::uint8_t> *wanted) {
    auto want = [&](std::uint32_t patch) { return patch < mesh_.radiating_patches && (!wanted || (*wanted)[patch]); };
    const Vector3 dx = x - origin_;
    x_ = {glm::dot(dx, t_), glm::dot(dx, b_)};
    nodes_.clear();
    extent_.clear();
    cells_.clear();
    nodes_.push_back({});  // the root: one leaf, nothing seen
    extent_.push_back({});
    Poly projected;
    for (std::size_t k = 0; k < sources_.size(); ++k) e_[k] = e_of(sources_[k]);
    // A solid goes in as its outline from points more than the lift outside it. Its planes that x
    // sees the front of by more than 1e-3 of the lift (faces seen nearer edge-on cover nothing)
    // give the depth over the outline.
    front_.clear();
    for (std::size_t m = 0; m < solids_.size(); ++m) {
        const Solid &solid = solids_[m];
        const int first = static_cast<int>(front_.size());
        double outside = 0;
        for (int h = solid.planes; h < solid.planes + solid.plane_count; ++h) {
            const LocalPlane &p = solid_planes_[h];
            const double e = e_of(p.n, p.d);
            outside = std::max(outside, -e);
            const bool front = e < -1e-3 * lift_;
            plane_front_[static_cast<std::size_t>(h)] = front;
            if (front) front_.push_back({p.n, e});
        }
        front_of_[m] = {first, static_cast<int>(front_.size()) - first};
        outline_[m] = outside > lift_;
        e_[solid.source] = outline_[m] ? -1.0 : 1.0;
    }
    if (cull_shells_) find_hidden_shells();
    touched_.clear();
    for (const int k : sequence_) {
        const Source &s = sources_[k];
        if (s.solid >= 0) {
            if (!outline_[s.solid]) continue;  // x is inside or on it: its patches go in
        } else {
            if (in_outline(s.shell)) continue;  // in its solid's outline
            if (s.shell >= 0 && cull_[s.shell] && e_[k] >= 0) continue;  // the back of a shell seen from outside it
        }
        if (!project(s, projected)) continue;  // seen edge-on
        std::array<Line, kSourceCorners> &lines = lines_[k];
        for (int m = 0; m < projected.n; ++m) lines[m] = line_through(projected.v[m], projected.v[m + 1 == projected.n ? 0 : m + 1]);
        insert(k, projected);
    }
    // What cannot block: behind everything its projection overlaps. One seen from the back, or
    // one that radiates nothing (obstruction-only), gives nothing and hides nothing.
    for (const int k : hull_) {
        const Source &s = sources_[k];
        if (in_outline(s.shell)) continue;  // its solid's member
        if (e_[k] < 0 && want(s.patch) && project(s, projected)) add_hull(k, projected);
    }
    // Sum the contour integrals of the leaves seen from the front (with lumped patches, of
    // every leaf that holds anything: what x sees of them is the rest).
    std::fill(visible_.begin(), visible_.end(), 0);
    grouped_.clear();
    const bool lumping = lumped_.first < lumped_.second;
    double covered = 0;
    for (int leaf = 0; leaf < static_cast<int>(nodes_.size()); ++leaf) {
        const Node &node = nodes_[leaf];
        if (node.front >= 0 || node.label < 0) continue;
        visible_[node.label] = 1;
        const Source &s = sources_[node.label];
        const std::uint32_t patch = s.patch;
        const bool front = e_[node.label] < 0;
        if (front && s.group()) grouped_.push_back({node.label, leaf});
        const bool counted = front && !s.group() && want(patch);  // radiates nothing, not wanted, or a face or solid (below)
        if (!counted && !lumping) continue;
        const double f = contour(cells_.data() + node.first, node.count);
        covered += f;
        if (!counted) continue;
        if (!counted_[patch]) counted_[patch] = 1, touched_.push_back(patch);  // (a sum can be 0 after a leaf: a mark)
        sum_[patch] += f;
    }
    if (lumping && want(lumped_.first)) {
        counted_[lumped_.first] = 1, touched_.push_back(lumped_.first);
        sum_[lumped_.first] = 1 - covered;
    }
    std::stable_sort(grouped_.begin(), grouped_.end(), [](const auto &a, const auto &b) { return a.first < b.first; });
    // A face's or solid's patches (those of a solid that x sees the front of): each one's
    // projection, cut down to each leaf that holds its face or solid, or whole where its face or
    // solid is seen whole.
    for (const int k : sequence_) {
        const Source &s = sources_[k];
        if (!s.group() || !visible_[k] || e_[k] >= 0) continue;
        const auto leaves = std::equal_range(grouped_.begin(), grouped_.end(), std::pair<int, int>{k, -1},
                                             [](const auto &a, const auto &b) { return a.first < b.first; });
        const auto [first, count] = members_of_[k];
        for (int m = first; m < first + count; ++m) {
            const Source &member = members_[m];
            const std::uint32_t patch = member.patch;
            if (!want(patch) || (s.solid >= 0 && e_of(member) >= 0) || !project(member, projected)) continue;  // (a solid's back)
            auto add = [&](const Poly &g) {
                if (!counted_[patch]) counted_[patch] = 1, touched_.push_back(patch);
                sum_[patch] += contour(g.v.data(), static_cast<std::size_t>(g.n));
            };
            if (seen_whole(k)) {
                add(projected);
                continue;
            }
            const Extent box = extent_of(projected.v.data(), projected.n);
            // The lines of its edges that can cut a leaf (member_edges_), their insides its own.
            Poly corners;  // its corners' projections, one for each of its edges (none dropped, as project() may)
            corners.n = member.count;
            for (int c = 0; c < member.count; ++c) corners.v[c] = projection(member.q[c]);
            const bool counter_clockwise = signed_area(corners) > 0;
            std::array<Line, kSourceCorners> edges;
            int cutting = 0;
            const std::array<int, kSourceCorners> &across = member_edges_[static_cast<std::size_t>(m)];
            for (int e = 0; e < member.count; ++e) {
                if (across[e] == kBoundary || (across[e] >= 0 && !plane_front_[static_cast<std::size_t>(across[e])])) continue;
                const Point2 &a = corners.v[e], &b = corners.v[e + 1 == member.count ? 0 : e + 1];
                if (a != b) edges[cutting++] = counter_clockwise ? line_through(a, b) : line_through(b, a);
            }
            for (auto it = leaves.first; it != leaves.second; ++it) {
                const Node &node = nodes_[it->second];
                if (extent_[it->second].misses(box)) continue;
                Poly part, in, behind;
                part.n = static_cast<int>(node.count);
                std::copy(cells_.begin() + node.first, cells_.begin() + node.first + node.count, part.v.begin());
                std::fill(part.tag.begin(), part.tag.begin() + part.n, -1);
                // As in descend(): the box passes most lines at once, and most parts are surely no slivers.
                bool empty = false;
                Shape shape = measure(k, part, false);
                for (int e = 0; e < cutting && !empty; ++e) {
                    const int clear = shape.box.side(edges[e], shape.eps);
                    if (clear != 0) {
                        empty = clear < 0;
                        continue;
                    }
                    Cut cut;
                    const int side = split(part, shape.eps, edges[e], -1, in, behind, &cut);
                    if (side < 0) empty = true;
                    else if (side == 0) {
                        empty = !surely_solid(cut, cut.front, shape.box) && sliver(in);
                        copy(in, part);
                        shape = measure(k, part, false);
                    }
                }
                if (!empty) add(part);
            }
        }
    }
    std::sort(touched_.begin(), touched_.end());
    out.clear();
    for (std::uint32_t j : touched_) {
        out.push_back({j, std::max(0.0, sum_[j])});
        sum_[j] = 0, counted_[j] = 0;
    }
    // The next point (of the same patch) sees much the same: what this one saw goes in first there.
    std::stable_partition(sequence_.begin(), sequence_.end(), [&](int k) { return visible_[k] != 0; });
}

bool HemisphereView::project(const Source &s, Poly &out) const {
    out.n = 0;
    if (s.solid >= 0) {
        // The convex hull of the corners' projections, counter-clockwise.
        std::array<Point2, kSourceCorners> p;
        for (int m = 0; m < s.count; ++m) p[m] = projection(s.q[m]);
        out.n = convex_hull(p.data(), s.count, out.v.data());
        for (int m = 0; m < out.n; ++m) out.tag[m] = m;
        return out.n >= 3 && !sliver(out);
    }
    for (int m = 0; m < s.count; ++m) {  // corners that project onto the one before are dropped: no zero-length edge
        const Point2 p = projection(s.q[m]);
        if (out.n == 0 || p != out.v[out.n - 1]) out.v[out.n] = p, out.tag[out.n] = out.n, ++out.n;
    }
    while (out.n > 1 && out.v[0] == out.v[out.n - 1]) --out.n;
    if (signed_area(out) < 0) std::reverse(out.v.begin(), out.v.begin() + out.n);
    return !sliver(out);
}

template <HemisphereView::Descent Mode, class Leaf>
void HemisphereView::descend(int source, const Poly &polygon, Leaf &&leaf) {
    stack_.resize(1);
    stack_[0].node = 0;
    copy(polygon, stack_[0].poly);
    Poly buffers[2];
    Poly *cur = &buffers[0], *front = &buffers[1];
    while (!stack_.empty()) {
        int at = stack_.back().node;
        copy(stack_.back().poly, *cur);
        stack_.pop_back();
        // What changes only when the fragment is cut: its least height, its rounding scale, and
        // its bounding box (centre and half extent), through which most lines are passed at once.
        Shape shape = measure(source, *cur, Mode == Descent::insert);
        // Down the tree while the fragment lies on one side of each line.
        for (;;) {
            const Node &node = nodes_[at];
            // Hidden everywhere below this node: by what its leaves hold (higher than all of it),
            // or (what cannot block, behind everything) by leaves that all hold something.
            bool hidden;
            if constexpr (Mode == Descent::hull) hidden = node.top < std::numeric_limits<double>::infinity();
            else hidden = shape.low >= node.top;
            if (hidden) {
                at = -1, ++dropped_;
                break;
            }
            if constexpr (Mode == Descent::hull) {
                if (extent_[at].misses(shape.box)) {  // nothing below this node hides any of it
                    at = kWhole;
                    break;
                }
            }
            if (node.front < 0) break;
            const int clear = shape.box.side(node.line, shape.eps);
            if (clear != 0) {
                at = clear > 0 ? node.front : node.back;
                continue;
            }
            // The part behind goes straight onto the stack (and off again if nothing is kept).
            stack_.emplace_back();
            Task &task = stack_.back();
            Cut cut;
            const int side = split(*cur, shape.eps, node.line, -1, *front, task.poly, &cut);
            if (side != 0) stack_.pop_back();
            else if (!surely_solid(cut, cut.back, shape.box) && sliver(task.poly)) stack_.pop_back(), ++dropped_;
            else task.node = node.back;
            if (side > 0) at = node.front;
            else if (side < 0) at = node.back;
            else {
                if (!surely_solid(cut, cut.front, shape.box) && sliver(*front)) {
                    at = -1, ++dropped_;
                    break;
                }
                at = node.front;
                std::swap(cur, front);
                shape = measure(source, *cur, Mode == Descent::insert);
            }
        }
        if (at != -1) leaf(at, *cur);
    }
}

void HemisphereView::insert(int source, const Poly &polygon) {
    const int dropped = dropped_;
    bool whole = true;
    descend<Descent::insert>(source, polygon, [&](int leaf, const Poly &g) { whole &= settle(leaf, source, g); });
    intact_[source] = whole && dropped_ == dropped;
}

// A source that cannot block lies behind every blocker whose leaves its projection reaches, and
// nothing comes after it there: its fragments in empty leaves are what it shows, summed at once.
void HemisphereView::add_hull(int source, const Poly &polygon) {
    const std::uint32_t patch = sources_[source].patch;
    descend<Descent::hull>(source, polygon, [&](int leaf, const Poly &g) {
        if (leaf != kWhole && nodes_[leaf].label >= 0) return;
        if (!counted_[patch]) counted_[patch] = 1, touched_.push_back(patch);
        sum_[patch] += contour(g.v.data(), static_cast<std::size_t>(g.n));
    });
}

bool HemisphereView::settle(int leaf, int source, const Poly &g) {
    const int old = nodes_[leaf].label;
    if (old >= 0) {
        Point2 centre(0.0);
        for (int k = 0; k < g.n; ++k) centre += g.v[k] / double(g.n);
        if (depth(source, centre) >= depth(old, centre)) return false;  // hidden here by what the leaf holds
        intact_[old] = 0;
    }
    // Replace the leaf by a chain of the source's edges that bound g: outside each, the old
    // leaf's label (and its cell cut down); inside them all, the source over exactly g.
    Poly cell, inside, outside;
    if (old >= 0) {
        const Node &n = nodes_[leaf];
        cell.n = static_cast<int>(n.count);
        std::copy(cells_.begin() + n.first, cells_.begin() + n.first + n.count, cell.v.begin());
        std::fill(cell.tag.begin(), cell.tag.begin() + cell.n, -1);
    }
    int current = leaf;
    unsigned done = 0;  // the source's edges already in the chain
    for (int k = 0; k < g.n; ++k) {
        const int tag = g.tag[k];
        if (tag < 0 || (done >> tag & 1u)) continue;
        done |= 1u << tag;
        const Line line = lines_[source][tag];
        int outer = -1;
        if (old >= 0) {
            const int side = split(cell, tolerance(cell), line, -1, inside, outside);
            if (side > 0 || (side == 0 && sliver(outside))) {  // the line does not cut the cell
                if (side == 0) copy(inside, cell);
                continue;
            }
            if (side < 0) copy(cell, outside), inside.n = 0;
            outer = new_leaf(old, &outside, current);
            copy(inside, cell);
        } else {
            outer = new_leaf(-1, nullptr, current);
        }
        const int inner = new_leaf(-1, nullptr, current);
        Node &node = nodes_[current];
        node.line = line;
        node.front = inner;
        node.back = outer;
        node.label = -1;
        current = inner;
    }
    Node &result = nodes_[current];
    result.label = source;
    result.first = static_cast<std::uint32_t>(cells_.size());
    result.count = static_cast<std::uint32_t>(g.n);
    result.top = highest(source, g.v.data(), g.n);
    extent_[current] = extent_of(g.v.data(), g.n);
    cells_.insert(cells_.end(), g.v.begin(), g.v.begin() + g.n);
    // Tops only come down (what replaces a label is nearer over its fragment) and extents only
    // grow: update the chain and the ancestors until one does not change.
    bool chain = current != leaf;
    for (int k = nodes_[current].parent; k >= 0; k = nodes_[k].parent) {
        const Node &front = nodes_[nodes_[k].front], &back = nodes_[nodes_[k].back];
        const double top = std::max(front.top, back.top);
        const Extent &a = extent_[nodes_[k].front], &b = extent_[nodes_[k].back];
        const Extent e{glm::min(a.lo, b.lo), glm::max(a.hi, b.hi)};
        if (!chain && top == nodes_[k].top && e.lo == extent_[k].lo && e.hi == extent_[k].hi) break;
        nodes_[k].top = top;
        extent_[k] = e;
        if (k == leaf) chain = false;
    }
    return true;
}

HemisphereView::Extent HemisphereView::extent_of(const Point2 *p, int n) {
    Extent e{p[0], p[0]};
    for (int k = 1; k < n; ++k) e.lo = glm::min(e.lo, p[k]), e.hi = glm::max(e.hi, p[k]);
    return e;
}

bool HemisphereView::inside(const Poly &q, const Point2 &p) {
    for (int m = 0; m < q.n; ++m) {
        const Point2 a = q.v[m], b = q.v[m + 1 == q.n ? 0 : m + 1];
        if ((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x) < 0) return false;
    }
    return true;
}

int HemisphereView::seen(const Vector3 &d) const {
    const double h = glm::dot(d, n_);
    if (h <= 0 || nodes_.empty()) return -1;
    const Point2 p(glm::dot(d, t_) / h, glm::dot(d, b_) / h);
    int k = 0;
    while (nodes_[k].front >= 0) k = nodes_[k].line.side(p) > 0 ? nodes_[k].front : nodes_[k].back;
    if (const int label = nodes_[k].label; label >= 0) {
        const Source &s = sources_[label];
        if (!s.group()) return static_cast<int>(s.patch);
        const auto [first, count] = members_of_[label];  // the face's or solid's patch whose projection holds p
        for (int m = first; m < first + count; ++m) {
            const Source &member = members_[m];
            if (s.solid >= 0 && e_of(member) >= 0) continue;  // a solid's back
            if (Poly q; project(member, q) && inside(q, p)) return static_cast<int>(member.patch);
        }
        return -1;
    }
    // Nothing that can block: the one patch of those that cannot whose projection holds p (seen
    // from the front, as view() takes them).
    Poly projected;
    for (const int s : hull_) {
        if (in_outline(sources_[s].shell) || e_[s] >= 0) continue;
        if (project(sources_[s], projected) && inside(projected, p)) return static_cast<int>(sources_[s].patch);
    }
    return -1;
}

namespace {

using SparseRow = std::vector<std::pair<std::uint32_t, double>>;

/// Σ_k a_k rows (sorted by j), into out.
void add_rows(std::span<const SparseRow *const> rows, SparseRow &out) {
    out.clear();
    for (const SparseRow *r : rows) out.insert(out.end(), r->begin(), r->end());
    std::sort(out.begin(), out.end(), [](const auto &a, const auto &b) { return a.first < b.first; });
    std::size_t w = 0;
    for (std::size_t k = 0; k < out.size(); ++k) {
        if (w > 0 && out[w - 1].first == out[k].first) out[w - 1].second += out[k].second;
        else out[w++] = out[k];
    }
    out.resize(w);
}

/// visit(j, a_j − b_j) for every j in either sorted row, increasing j.
template <class Visit>
void for_each_difference(const SparseRow &a, const SparseRow &b, Visit visit) {
    std::size_t p = 0, q = 0;
    while (p < a.size() || q < b.size()) {
        if (q == b.size() || (p < a.size() && a[p].first < b[q].first)) visit(a[p].first, a[p].second), ++p;
        else if (p == a.size() || b[q].first < a[p].first) visit(b[q].first, -b[q].second), ++q;
        else visit(a[p].first, a[p].second - b[q].second), ++p, ++q;
    }
}

class RowIntegrator {
  public:
    /// With `lumped` (an enclosure's patches, hemisphere_row), row i gives them as one entry
    /// where its views hold everything.
    RowIntegrator(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::pair<std::uint32_t, std::uint32_t> lumped = {0, 0})
        : mesh_(mesh), g_(g), i_(i), acc_(mesh.radiating_patches, 0.0), error_(mesh.radiating_patches, 0.0),
          state_(mesh.radiating_patches, EntryState::absent), in_rule_(mesh.radiating_patches, 0), lumped_(lumped) {}

    /// Row i, increasing j; nothing where the lumped entry's estimate exceeds its target after
    /// the views (it cannot be refined alone: hemisphere_row then goes without lumping).
    std::optional<std::vector<RowEntry>> integrate(double tolerance) {
        const bool partial = choose_views(tolerance);
        // The lumped entry is the rest of what each point sees: only where the views hold every blocker.
        if (partial || lumped(i_)) lumped_ = {0, 0};
        find_row_cuts();
        find_afresh();
        if (!partial || viewed_ > 0) view_.emplace(mesh_, g_, i_, partial ? &include_ : nullptr, lumped_);
        whole_second_ = !partial;  // most of what patch i faces can block: its shadows are everywhere
        return integrate_views(row_pieces(), tolerance);
    }

    /// Whether patch j is one of the lumped ones (their entry: the first's).
    bool lumped(std::uint32_t j) const { return j >= lumped_.first && j < lumped_.second; }

    /// The region's 2 × 2 Gauss rule, Σ_k w_k f(x_k) · fraction, over the entries of a level of
    /// the views: all of them (false), or only those of the second (true: near_view_).
    SparseRow rule(const Region &r, bool second) {
        quadrature::patch_rule(r.corners.span(), 2, nodes_);
        touched_.clear();
        const Normal3 &ni = mesh_.patches[i_].normal;
        HemisphereView *view = second && !whole_second_ ? (near_view_ ? &*near_view_ : nullptr) : (view_ ? &*view_ : nullptr);
        // The views give only their entries (not the clear ones, which they may hold as blockers
        // of others): the second level's, or all those of in_views_.
        const std::vector<std::uint8_t> *wanted = second ? &second_wanted_ : in_views_.empty() ? nullptr : &in_views_;
        for (const quadrature::Node &node : nodes_) {
            if (view) {
                view->view(node.x, seen_, wanted);
                for (const auto &[j, f] : seen_) {
                    if (!in_rule_[j]) in_rule_[j] = 1, touched_.push_back(j);
                    acc_[j] += node.w * r.fraction * f;
                }
            }
            for (const Clear &c : clear_) {  // what x sees of A_j: its part in front of i's plane, from the front
                if (second && !near_[c.j]) continue;
                const double f = c.plane.side(node.x) > 0 ? analytic::contour_sum(node.x, ni, c.corners()) : 0.0;
                if (!in_rule_[c.j]) in_rule_[c.j] = 1, touched_.push_back(c.j);
                acc_[c.j] += node.w * r.fraction * f;
            }
        }
        std::sort(touched_.begin(), touched_.end());
        SparseRow out;
        out.reserve(touched_.size());
        for (std::uint32_t j : touched_) out.push_back({j, acc_[j]}), acc_[j] = 0, in_rule_[j] = 0;
        return out;
    }

    struct Cell {
        Region region;
        std::array<SparseRow, 4> child_rules;
        SparseRow fine;
        SparseRow error;  // |fine_j − coarse_j|
    };

    Cell make_cell(const Region &r, const SparseRow &coarse, bool second) {
        Cell c{r, {}, {}, {}};
        const std::array<Region, 4> children = split(r);
        for (int k = 0; k < 4; ++k) c.child_rules[k] = rule(children[k], second);
        const std::array<const SparseRow *, 4> parts{&c.child_rules[0], &c.child_rules[1], &c.child_rules[2], &c.child_rules[3]};
        add_rows(parts, c.fine);
        for_each_difference(c.fine, coarse, [&](std::uint32_t j, double d) { c.error.push_back({j, std::abs(d)}); });
        return c;
    }

    /// Entry j of a sparse row (0 where it has none).
    static double value_at(const SparseRow &r, std::uint32_t j) {
        const auto it = std::lower_bound(r.begin(), r.end(), j, [](const auto &e, std::uint32_t q) { return e.first < q; });
        return it != r.end() && it->first == j ? it->second : 0.0;
    }

    struct Clear {  // an entry whose shaft holds nothing that can block
        std::uint32_t j;
        int n;
        std::array<Point3, 5> polygon;  // A_j's part in front of i's plane (a quad cut once)
        Plane plane;                    // A_j's
        std::span<const Point3> corners() const { return {polygon.data(), static_cast<std::size_t>(n)}; }
    };

    /// What the views are made of. Where at least half of the patches in front of i's plane can
    /// block (PatchGeometry::blocks), the trees hold everything and give every entry: returns
    /// false. Otherwise each entry's shaft from patch i is searched for blockers first (a shaft
    /// costs about as much as one tree spends on ten entries). An entry whose shaft holds none
    /// has f_j(x) = F(x → A_j) at every x of patch i, by the contour formula alone: it goes to
    /// clear_. The trees hold only the other entries (in_views_) and the blockers in front of i's
    /// plane (include_). Returns true. Either way a view gives every entry at its point, so its
    /// factors still sum to what the point sees in all.
    bool choose_views(double tolerance) {
        const Plane plane_i = plane_of(mesh_.patches[i_]);
        const double lift = kLift * g_.scene_diagonal;
        std::size_t sources = 0, blockers = 0;
        include_.assign(mesh_.patches.size(), 0);
        for (std::uint32_t k = 0; k < mesh_.patches.size(); ++k) {
            if (k == i_) continue;
            const auto c = g_.polygon(k);
            if (std::none_of(c.begin(), c.end(), [&](const Point3 &p) { return plane_i.side(p) > lift; })) continue;
            ++sources;
            if (g_.blocks[k]) ++blockers, include_[k] = 1;
        }
        if (2 * blockers >= sources) return false;
        in_views_.assign(mesh_.radiating_patches, 0);
        clearance_.assign(mesh_.radiating_patches, Clearance::blocked);
        sharp_.assign(mesh_.radiating_patches, 0);
        for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j) {
            if (j == i_ || !faces_each_other(mesh_, g_, i_, j)) continue;
            const Receiver receiver(g_.polygon(j), mesh_.patches[j].normal, plane_i);
            if (receiver.empty()) continue;
            if (blockers > 0) {
                entry_candidates(j, receiver, candidates_);
                if (!candidates_.empty()) {
                    include_[j] = in_views_[j] = 1, ++viewed_;
                    sharp_[j] = sharp_shadows(j, candidates_);
                    continue;
                }
            }
            const auto front = receiver.polygon();
            if (front.size() > 5) throw std::logic_error("hemisphere: a patch's front part has more than 5 corners");
            Clear c{j, static_cast<int>(front.size()), {}, plane_of(mesh_.patches[j])};
            std::copy(front.begin(), front.end(), c.polygon.begin());
            if (integrate_far(c, tolerance)) {
                clearance_[j] = Clearance::far;
                continue;
            }
            clear_.push_back(c);
            clearance_[j] = Clearance::clear;
        }
        return true;
    }

    /// A lower bound on the distance between patches a and b, from spheres about their centroids.
    double separation(std::uint32_t a, std::uint32_t b) const {
        return glm::length(mesh_.patches[a].centroid - mesh_.patches[b].centroid) - g_.radius[a] - g_.radius[b];
    }
    double separation(std::uint32_t j) const { return separation(i_, j); }

    /// Whether an occluder in entry j's shaft lies so near patch i, compared with A_j, that the
    /// edge of its shadow on patch i (as A_j's points cast it) is sharp at the scale of patch i
    /// (kSharp):
    /// that edge's penumbra is about diam(A_j) · a / b wide (a, b: the occluder's distances from
    /// patch i and from A_j), here bounded from below with a ≥ the spheres' separation and b ≤
    /// the centroids' distance and both radii.
    bool sharp_shadows(std::uint32_t j, std::span<const std::uint32_t> occluders) const {
        const double dj = g_.diameter[j], limit = kSharp * g_.diameter[i_], ri = g_.radius[i_], rj = g_.radius[j];
        const Point3 &ci = mesh_.patches[i_].centroid, &cj = mesh_.patches[j].centroid;
        for (std::uint32_t k : occluders) {
            const Point3 &ck = mesh_.patches[k].centroid;
            const double rk = g_.radius[k];
            const double a = std::max(0.0, glm::length(ci - ck) - ri - rk), b = glm::length(ck - cj) + rk + rj;
            if (dj * a < limit * b) return true;
        }
        return false;
    }

    /// A clear entry at least patch i's size away from it, whose plane does not cut it: f_j is
    /// smooth over patch i, and its 3 × 3 Gauss rule is taken, with |Q3 − Q2| as the error,
    /// where that is small enough (kFarShare, kFarAgreement; far_). Its 13 points replace the
    /// views' 80. The views' row sum then lacks Σ_far f_j at each point, a smooth function that
    /// their rule integrates as closely as these rules do, so the second phase's correction
    /// still holds and the row's sum moves by at most the far entries' errors.
    bool integrate_far(const Clear &c, double tolerance) {
        const std::uint32_t j = c.j;
        if (cuts_patch_i(j)) return false;
        const auto pi = g_.polygon(i_);
        if (!(separation(j) >= g_.diameter[i_])) return false;
        const Normal3 &ni = mesh_.patches[i_].normal;
        double q[2] = {0, 0};
        for (int order : {2, 3}) {
            quadrature::patch_rule(pi, order, nodes_);
            for (const quadrature::Node &node : nodes_) q[order - 2] += node.w * analytic::contour_sum(node.x, ni, c.corners());
        }
        const double error = std::abs(q[1] - q[0]);
        if (error > std::min(kFarShare * tolerance, kFarAgreement)) return false;
        far_.push_back({j, q[1], error});
        return true;
    }

    /// Whether one convex solid (PatchGeometry::shell_planes) among the blockers in entry j's
    /// shaft hides all of A_j's part in front of patch i from all of patch i: F_ij = 0 exactly.
    /// S's shadow from a point (the points whose segments to it cross S's surface) is convex:
    /// where the segments from p to two points cross it, the segment from p to a point between
    /// them crosses the segment joining those crossings, inside S. So S hides all of A_j from a
    /// point where it hides A_j's corners, and the points from which it hides all of A_j (the
    /// intersection of the shadows of A_j's points) form a convex set, which holds patch i where
    /// it holds patch i's corners: every segment from a corner of patch i to a corner of A_j
    /// must cross S's surface. A segment does where it passes through S taken 1e-9 of the
    /// scene's size smaller (so that grazing S does not count) and one of its ends lies outside
    /// S (a segment inside a room, the solid its walls bound, crosses nothing).
    bool hidden_by_one_shell(std::uint32_t j) {
        const Receiver receiver(g_.polygon(j), mesh_.patches[j].normal, plane_of(mesh_.patches[i_]));
        if (receiver.empty()) return true;
        entry_candidates(j, receiver, candidates_);
        const double eps = kSceneEps * g_.scene_diagonal;
        auto crosses = [&](const std::vector<Plane> &solid, const Point3 &a, const Point3 &b) {
            auto outside = [&](const Point3 &p) { return std::any_of(solid.begin(), solid.end(), [&](const Plane &h) { return h.side(p) > eps; }); };
            if (!outside(a) && !outside(b)) return false;
            double t0 = 0, t1 = 1;
            for (const Plane &h : solid) {
                const double sa = h.side(a) + eps, sb = h.side(b) + eps;  // ≤ 0 inside the smaller solid
                if (sa > 0 && sb > 0) return false;
                if (sa > 0) t0 = std::max(t0, sa / (sa - sb));
                else if (sb > 0) t1 = std::min(t1, sa / (sa - sb));
            }
            return t0 < t1;
        };
        int tried = -1;
        for (std::uint32_t k : candidates_) {
            const int s = g_.shell[k];
            if (s < 0 || s == tried || g_.shell_planes[s].empty()) continue;
            tried = s;  // a shell's patches come one after another more often than not
            const std::vector<Plane> &solid = g_.shell_planes[s];
            bool all = true;
            for (const Point3 &a : g_.polygon(i_))
                for (const Point3 &b : receiver.polygon())
                    if (all && !crosses(solid, a, b)) all = false;
            if (all) return true;
        }
        return false;
    }

    /// Whether entry j takes the views' second level whatever its estimate: it touches an edge of
    /// patch i or its plane cuts patch i (phase 2 starts from its cells), it is nearer than patch
    /// i's size, or its shadows are sharp (sharp_shadows).
    bool second_whatever(std::uint32_t j) const {
        return contact_of(j) || kinked(j) || separation(j) < g_.diameter[i_] || (!sharp_.empty() && sharp_[j]);
    }

    /// Phase 1 (views) in two levels, over the row's pieces of patch i (row_pieces). The first
    /// gives every entry: each piece's 2 × 2 rule and its quarters' (20 views of everything the
    /// views hold), the quarters' sum the value and its difference from the piece's rule the error
    /// estimate. The second splits every piece for the entries that need it (near_: their
    /// estimates exceed the tolerance, they lie less than patch i's size away or have sharp
    /// shadows, or phase 2 starts from their cells whatever their estimates), with views that
    /// hold only those entries and the blockers in their shafts (near_view_). Phase 2: every
    /// entry still over the tolerance is refined alone (refine_entry).
    std::optional<std::vector<RowEntry>> integrate_views(const std::vector<Region> &roots, double tolerance) {
        std::vector<Cell> cells;  // the first level's cells, then the second level's
        std::vector<std::size_t> first_level, second_level;
        for (const Region &root : roots) {
            check_interrupt();
            // With every entry in the second level, the first level's rules serve only as its
            // coarse ones: the pieces' own rules are not made.
            cells.push_back(make_cell(root, whole_second_ ? SparseRow{} : rule(root, false), false));
            first_level.push_back(cells.size() - 1);
        }
        std::vector<double> &E = error_;
        std::vector<double> F(acc_.size(), 0.0);
        std::vector<std::uint32_t> entries;  // every j that some cell has an error for
        auto add = [&](const std::vector<std::size_t> &level, auto wanted) {
            for (std::size_t k : level) {
                for (const auto &[j, f] : cells[k].fine)
                    if (wanted(j)) F[j] += f;
                for (const auto &[j, e] : cells[k].error) {
                    if (!wanted(j)) continue;
                    E[j] += e;
                    if (state_[j] == EntryState::absent) state_[j] = EntryState::in_row, entries.push_back(j);
                }
            }
        };
        add(first_level, [](std::uint32_t) { return true; });
        // The entries that take the second level whatever their estimates, also where no point
        // saw them: the light can fall between every point as shadows can (floor patches under a
        // desk's edge see ceiling patches through a strip along it: up to 3.1e-5 that no point
        // of the first level saw, estimate 0). Those that one convex solid hides from all of
        // patch i are 0.
        if (!whole_second_ && !in_views_.empty())
            for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j)
                if (in_views_[j] && state_[j] == EntryState::absent && !afresh_[j] && second_whatever(j) && !hidden_by_one_shell(j)) state_[j] = EntryState::in_row, entries.push_back(j);
        // Where every entry takes the second level (most of what patch i faces can block), it
        // takes it whether or not a point of the first level saw it: on 85 sampled rows of the
        // 2720-patch cube grid, 2072 of 16 964 such entries (contacts and kinks aside, which
        // phase 2 takes anyway) got up to 2.7e-5 there, where the first level had 0, estimate 0.
        if (whole_second_) {
            for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j)
                if (j != i_ && state_[j] == EntryState::absent && !afresh_[j] && !lumped(j) && faces_each_other(mesh_, g_, i_, j)) state_[j] = EntryState::in_row, entries.push_back(j);
            if (lumped_.first < lumped_.second && state_[lumped_.first] == EntryState::absent) state_[lumped_.first] = EntryState::in_row, entries.push_back(lumped_.first);
        }
        std::sort(entries.begin(), entries.end());
        // The second level's entries. Shadows between every point count in the first level's
        // estimates (unsampled_shadows), so that an entry whose 20 points per piece all miss a
        // shadow in its shaft goes on. Where the second level's trees would hold most of what
        // the first level's hold (where most of what patch i faces can block, and in a grid of
        // cubes, where most entries have sharp shadows), every entry takes the second level in
        // the first level's trees: a tree costs about the same for any entries it gives.
        near_.assign(mesh_.radiating_patches, 0);
        std::vector<std::uint8_t> hold(mesh_.patches.size(), 0);  // what the second level's views hold
        std::size_t held = 0;
        bool any_near = false;
        for (std::uint32_t j : entries) {
            if (afresh_[j]) continue;  // integrated afresh over pieces of its own: the views' values are not used
            if (!whole_second_ && !second_whatever(j) && E[j] <= tolerance) {
                if (F[j] > tolerance) E[j] = std::max(E[j], unsampled_shadows(j, cells, first_level));
                if (E[j] <= tolerance) continue;
            }
            near_[j] = 1, any_near = true;
            if (whole_second_ || clear(j)) continue;  // clear: by the contour formula at each point (rule)
            if (!hold[j]) hold[j] = 1, ++held;
            const Receiver receiver(g_.polygon(j), mesh_.patches[j].normal, plane_of(mesh_.patches[i_]));
            if (receiver.empty()) continue;
            entry_candidates(j, receiver, candidates_);
            for (std::uint32_t k : candidates_)
                if (!hold[k]) hold[k] = 1, ++held;
        }
        // The first level's row sum is the exact one where its points' factors sum to a constant
        // (1 in a closed enclosure): the second level's change goes back onto the other entries
        // with phase 2's (see there).
        double correction = 0;
        if (any_near) {
            if (!whole_second_ && view_ && 2 * held > view_->size()) {
                whole_second_ = true;
                for (std::uint32_t j : entries) near_[j] = !afresh_[j];
            } else if (!whole_second_ && held > 0) {
                near_view_.emplace(mesh_, g_, i_, &hold);
            }
            second_wanted_.assign(mesh_.radiating_patches, 0);
            for (std::uint32_t j : entries) second_wanted_[j] = near_[j] && (in_views_.empty() || in_views_[j]);
            for (std::size_t r : first_level) {
                check_interrupt();
                const std::array<Region, 4> quarters = split(cells[r].region);
                for (int k = 0; k < 4; ++k) {
                    SparseRow coarse;  // the quarter's first-level rule, over the second level's entries
                    for (const auto &e : cells[r].child_rules[k])
                        if (near_[e.first]) coarse.push_back(e);
                    cells.push_back(make_cell(quarters[k], coarse, true));
                    second_level.push_back(cells.size() - 1);
                }
            }
            for (std::uint32_t j : entries)
                if (near_[j]) correction -= F[j], F[j] = E[j] = 0;
            add(second_level, [&](std::uint32_t j) { return near_[j] != 0; });
            for (std::uint32_t j : entries)
                if (near_[j]) correction += F[j];
        }
        auto cells_of = [&](std::uint32_t j) -> const std::vector<std::size_t> & { return near_[j] ? second_level : first_level; };
        // An entry that the views' rules cannot resolve (find_afresh) is refined alone whatever its
        // estimate: E ≥ 1 until then (every entry lies in [0, 1]). So is an entry that touches an
        // edge of patch i (its cells on the contact are split small: see refine_entry). One whose
        // plane cuts patch i elsewhere than along the row's cuts (kinked): f_j is 0 behind the
        // plane and, in front, falls to 0 at it like the distance. Where a cell's points all lie
        // in front, the rules integrate the front's smooth continuation over the whole cell,
        // negative behind, and agree on it (a floor patch cut 0.19 into its 0.34 width by a
        // cabinet face's plane: 1.5e-4 short, estimate 2.4e-5), and a thin strip in front can
        // hold no point at all. The cells the plane cuts count their bound instead of their
        // estimates (kink_bound); where the sum exceeds the tolerance, the entry is integrated
        // afresh over the front part (refine_entry), where f_j is smooth. Refining every kinked
        // entry alone, whatever its bound, would spend most of phase 2 on entries far below the
        // tolerance.
        for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j) {
            if (j == i_ || lumped(j) || !faces_each_other(mesh_, g_, i_, j) || far(j)) continue;  // (an enclosure touches nothing)
            if (!afresh_[j] && !contact_of(j) && !kinked(j)) continue;
            if (!afresh_[j] && !contact_of(j) && state_[j] != EntryState::absent) {  // kinked alone, and in the views' cells: bounded there
                E[j] = kink_bound(j, cells, cells_of(j));
                kink_bounded_.push_back(j);
                continue;
            }
            if (state_[j] == EntryState::absent) state_[j] = EntryState::in_row, entries.push_back(j);
            E[j] = std::max(E[j], 1.0);
        }
        std::sort(entries.begin(), entries.end());
        // Shadows between every point: an entry whose views saw no shadow in some cell, though
        // occluders stand in the cell's shaft, may be too large by up to that cell's value (the
        // entries at most the tolerance cannot be off by more). The first level's were counted above.
        // (Not the lumped entry: its shaft is the whole room's, so the guard would take its whole
        // value. Where the points miss a shadow on it they miss the entry that casts it, which
        // then counts too little by as much: the open case of shadows between every point.)
        for (std::uint32_t j : entries)
            if (near_[j] && !lumped(j) && F[j] > tolerance && E[j] <= tolerance) E[j] = std::max(E[j], unsampled_shadows(j, cells, second_level));
        // Phase 2. The views' row sum is exact where their points' factors sum to a constant (1 in
        // a closed enclosure), so the other entries' errors sum to minus the change of those refined
        // alone. That change goes back onto them, which keeps the row's sum, and counts in their
        // estimates: first in proportion to their error estimates (capped at their values where it
        // takes away, so that none goes negative), and what those cannot hold in proportion to the
        // values (an under-resolved edge shared with a neighbour leaves a little too much on every
        // entry that fills the rest of the hemisphere). An entry that this takes over the tolerance
        // is refined alone too.
        // `correction` goes on as Σ over the entries refined alone of their change.
        refined_ = 0;
        // The lumped entry stands for the enclosure's patches that face patch i: its target is
        // their tolerances summed, what those entries one by one would promise of their sum.
        double lumped_tolerance = 0;
        for (std::uint32_t j = lumped_.first; j < lumped_.second; ++j)
            if (faces_each_other(mesh_, g_, i_, j)) lumped_tolerance += tolerance;
        for (;;) {
            auto first_of = [&](std::uint32_t j) { return correction > 0 ? std::min(E[j], F[j]) : E[j]; };
            auto second_of = [&](std::uint32_t j) { return correction > 0 ? F[j] - first_of(j) : F[j]; };
            double first = 0, second = 0;  // Σ of the other entries' weights
            for (std::uint32_t j : entries)
                if (state_[j] != EntryState::refined_alone) first += first_of(j), second += second_of(j);
            // Scales such that Σ shares = correction where the values allow (≤ 1 where they are taken).
            auto scale = [&](double amount, double budget) {
                return budget <= 0 ? 0.0 : amount > 0 ? std::min(1.0, amount / budget) : amount / budget;
            };
            const double s1 = scale(correction, first), s2 = scale(correction - s1 * first, second);
            auto share = [&](std::uint32_t j) { return s1 * first_of(j) + s2 * second_of(j); };
            bool more = false;
            for (std::uint32_t j : entries)
                if (state_[j] != EntryState::refined_alone && E[j] + std::abs(share(j)) > (lumped(j) ? lumped_tolerance : tolerance)) {
                    if (lumped(j)) return std::nullopt;
                    check_interrupt();
                    const double before = F[j];
                    refine_entry(j, cells, cells_of(j), tolerance, F[j], E[j]);
                    correction += F[j] - before;
                    state_[j] = EntryState::refined_alone, ++refined_, more = true;
                }
            if (more) continue;
            for (std::uint32_t j : entries)
                if (state_[j] != EntryState::refined_alone) {
                    const double s = share(j);
                    F[j] -= s, E[j] += std::abs(s);
                }
            break;
        }
        std::vector<RowEntry> row;
        row.reserve(entries.size() + far_.size());
        auto far_entry = far_.begin();  // merged in: both increase in j
        for (std::uint32_t j : entries) {
            for (; far_entry != far_.end() && far_entry->j < j; ++far_entry) row.push_back(*far_entry);
            if (F[j] != 0 || E[j] != 0) row.push_back({j, F[j], E[j]});  // (no point saw it at any level: none)
            E[j] = 0, state_[j] = EntryState::absent;
        }
        row.insert(row.end(), far_entry, far_.end());
        regions_ = static_cast<int>(second_level.empty() ? first_level.size() : second_level.size());
        return row;
    }

    /// Entry j's error estimate from the views' cells where its plane cuts patch i (kinked), and
    /// not along the row's cuts: in a cell that the plane cuts, f_j is 0 behind it and between 0
    /// and the unoccluded factor u_j in front, so the true integral and the rules' value (of f_j
    /// at points, with positive weights) both lie between 0 and U, ∫ u_j over the cell's front
    /// part: the cell's error is at most max(value, U − value). U is taken by the 3 × 3 Gauss rule
    /// over the front part (u_j is smooth there), plus |Q3 − Q2|. In the cells the plane does not
    /// cut, f_j is smooth and their estimates stand.
    double kink_bound(std::uint32_t j, const std::vector<Cell> &cells, const std::vector<std::size_t> &active) {
        const Plane plane_j = plane_of(mesh_.patches[j]);
        const Receiver receiver(g_.polygon(j), mesh_.patches[j].normal, plane_of(mesh_.patches[i_]));
        const Normal3 &ni = mesh_.patches[i_].normal;
        const double eps = kRelEps * g_.diameter[i_], whole = glm::length(vector_area(g_.polygon(i_)));
        double bound = 0;
        std::vector<Polygon3> parts;
        for (std::size_t k : active) {
            const Cell &c = cells[k];
            const double value = value_at(c.fine, j);
            const auto corners = c.region.corners.span();
            if (!cuts(plane_j, corners, eps) || receiver.empty()) {
                bound += value_at(c.error, j);
                continue;
            }
            front_part(corners, plane_j, parts);
            double q[2] = {0, 0};
            for (const Polygon3 &part : parts) {
                const double fraction = glm::length(vector_area(part.span())) / whole;
                for (int order : {2, 3}) {
                    quadrature::patch_rule(part.span(), order, nodes_);
                    for (const quadrature::Node &node : nodes_) q[order - 2] += node.w * fraction * analytic::contour_sum(node.x, ni, receiver.polygon());
                }
            }
            bound += std::max(value, q[1] - value) + std::abs(q[1] - q[0]);
        }
        return bound;
    }

    /// Whether A_j's plane cuts patch i (corners more than a relative 1e-12 on both sides).
    bool cuts_patch_i(std::uint32_t j) const { return cuts(plane_of(mesh_.patches[j]), g_.polygon(i_), kRelEps * g_.diameter[i_]); }

    /// Whether A_j stands on patch i: its plane cuts patch i along a line that A_j touches
    /// (within 1e-9 of the scene's size). f_j is 0 behind the plane and jumps, where A_j meets
    /// patch i, to as much as ½ in front of it: a jump across the views' cells that their rules
    /// cannot resolve, however they agree.
    bool stands_on(std::uint32_t j) const {
        const std::optional<std::array<Point3, 2>> cut = chord(j);
        return cut && segment_polygon_distance((*cut)[0], (*cut)[1], g_.polygon(j), mesh_.patches[j].normal) <= kSceneEps * g_.scene_diagonal;
    }

    /// Where A_j's plane cuts patch i (cuts_patch_i): the chord between the corners on the plane
    /// and where edges cross it (patch i is convex: two points).
    std::optional<std::array<Point3, 2>> chord(std::uint32_t j) const {
        if (!cuts_patch_i(j)) return std::nullopt;
        const Plane plane_j = plane_of(mesh_.patches[j]);
        const auto c = g_.polygon(i_);
        const double eps = kRelEps * g_.diameter[i_];
        std::array<Point3, 2> cut;
        int n = 0;
        for (std::size_t k = 0, l = c.size() - 1; k < c.size() && n < 2; l = k++) {
            const double sl = plane_j.side(c[l]), sk = plane_j.side(c[k]);
            if (std::abs(sk) <= eps) cut[n++] = c[k];
            else if ((sl > eps && sk < -eps) || (sl < -eps && sk > eps)) cut[n++] = c[l] + (sl / (sl - sk)) * (c[k] - c[l]);
        }
        if (n != 2) return std::nullopt;
        return cut;
    }

    /// row_cuts_: the planes of the blockers that stand on patch i (stands_on), each once. What
    /// such a blocker hides from a point of patch i changes at once where the point crosses its
    /// plane (a box resting on a floor patch hides all of A_j from the points under it, and maybe
    /// little from those just beside it).
    void find_row_cuts() {
        row_cuts_.clear();
        for (std::uint32_t k = 0; k < mesh_.patches.size(); ++k)
            if (k != i_ && g_.blocks[k] && stands_on(k) && !on_row_cut(*chord(k))) row_cuts_.push_back(plane_of(mesh_.patches[k]));
    }

    /// The pieces of patch i that the views integrate over: the patch cut along row_cuts_ (both
    /// sides kept), so that no blocker's jump lies inside one (a floor patch under a cabinet's
    /// edge: the part under it sees nothing, the part beside it the room).
    std::vector<Region> row_pieces() const {
        Polygon3 whole;
        const auto c = g_.polygon(i_);
        whole.n = static_cast<int>(c.size());
        std::copy(c.begin(), c.end(), whole.v.begin());
        return regions_of({whole}, row_cuts_);
    }

    /// Whether a chord through patch i lies on one of the row's cuts (within 1e-9 of the scene's
    /// size).
    bool on_row_cut(const std::array<Point3, 2> &cut) const {
        const double eps = kSceneEps * g_.scene_diagonal;
        return std::any_of(row_cuts_.begin(), row_cuts_.end(), [&](const Plane &h) { return std::abs(h.side(cut[0])) <= eps && std::abs(h.side(cut[1])) <= eps; });
    }

    /// Whether A_j's plane cuts patch i (cuts_patch_i) along a line that is not one of the row's
    /// cuts: f_j then has a kink inside a piece of the row.
    bool kinked(std::uint32_t j) const {
        if (!cuts_patch_i(j)) return false;
        const std::optional<std::array<Point3, 2>> cut = chord(j);
        return !cut || !on_row_cut(*cut);
    }

    /// afresh_[j]: the views' rules cannot resolve f_j, however they agree, and entry j is
    /// integrated afresh over pieces of patch i of its own (pieces()): A_j touches an edge or
    /// chord of patch i along only part of it (Contact::cuts). The contacts found on the way are
    /// kept for refine_entry (contact_of).
    void find_afresh() {
        afresh_.assign(mesh_.radiating_patches, 0);
        contacts_.clear();
        for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j) {
            if (j == i_ || lumped(j) || !faces_each_other(mesh_, g_, i_, j)) continue;  // (an enclosure touches nothing)
            std::optional<Contact> touch = contact(j);
            if (!touch) continue;
            afresh_[j] = !touch->cuts.empty();
            contacts_.emplace_back(j, std::move(*touch));
        }
    }

    /// Where A_j touches an edge of patch i, or the chord that its plane cuts through patch i
    /// (A_j stands on it): the segment of the edge or chord it touches, and the planes through
    /// the segment's ends that lie inside the edge or chord, across it. Along the contact f_j is
    /// logarithmically singular. Where A_j touches along only part of it (non-conforming meshes:
    /// a wall patch on a floor patch's edge, offset; a cabinet face's patch standing on a floor
    /// patch), f_j is singular at the contact's ends too, and where such an end lies inside the
    /// edge no cell's rules see it: their estimates can be 6× short. The cuts make those ends
    /// corners of the pieces (as at a shared edge's ends, where the rules converge).
    struct Contact {
        Point3 a, b;
        std::vector<Plane> cuts;
    };
    std::optional<Contact> contact(std::uint32_t j) const {
        Contact out;
        const Plane plane_i = plane_of(mesh_.patches[i_]), plane_j = plane_of(mesh_.patches[j]);
        const double eps = kSceneEps * g_.scene_diagonal;
        const auto c = g_.polygon(i_);
        // Patch i's edge on A_j's plane.
        int edge = -1;
        for (std::size_t k = 0, l = c.size() - 1; k < c.size(); l = k++)
            if (std::abs(plane_j.side(c[l])) <= eps && std::abs(plane_j.side(c[k])) <= eps) edge = static_cast<int>(l);
        Point3 a, b;
        if (edge >= 0) a = c[edge], b = c[(edge + 1) % c.size()];
        else if (const std::optional<std::array<Point3, 2>> cut = chord(j)) a = (*cut)[0], b = (*cut)[1];
        else return std::nullopt;
        const Vector3 d = b - a;
        const double dd = glm::dot(d, d);
        // A_j's points on patch i's plane: its corners on it and where its edges cross it.
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        const auto q = g_.polygon(j);
        for (std::size_t k = 0, l = q.size() - 1; k < q.size(); l = k++) {
            const double sl = plane_i.side(q[l]), sk = plane_i.side(q[k]);
            auto add = [&](const Point3 &p) { const double t = glm::dot(p - a, d) / dd; lo = std::min(lo, t), hi = std::max(hi, t); };
            if (std::abs(sk) <= eps) add(q[k]);
            if ((sl > eps && sk < -eps) || (sl < -eps && sk > eps)) add(q[l] + (sl / (sl - sk)) * (q[k] - q[l]));
        }
        const double t_eps = eps / std::sqrt(dd);
        if (!(hi > t_eps && lo < 1 - t_eps) || hi - lo <= t_eps) return std::nullopt;  // no contact along the edge
        const Vector3 n = d / std::sqrt(dd);
        for (double t : {lo, hi})
            if (t > t_eps && t < 1 - t_eps) out.cuts.push_back({n, glm::dot(n, a + t * d)});
        out.a = a + std::max(lo, 0.0) * d, out.b = a + std::min(hi, 1.0) * d;
        return out;
    }

    /// Entry j's contact with an edge of patch i, or null (find_afresh).
    const Contact *contact_of(std::uint32_t j) const {
        const auto it = std::lower_bound(contacts_.begin(), contacts_.end(), j, [](const auto &e, std::uint32_t k) { return e.first < k; });
        return it != contacts_.end() && it->first == j ? &it->second : nullptr;
    }

    /// The regions an entry's integral starts from afresh: the part of patch i in front of A_j's
    /// plane, cut along the row's cuts and the contact's (regions_of), so that f_j has no jump
    /// inside any and its singular points are corners.
    std::vector<Region> pieces(std::uint32_t j, const Contact *touch) const {
        std::vector<Polygon3> parts;
        Polygon3 front;  // one convex polygon: a quad stays a quad (cut across in regions_of), not a fan
        if (!front_part(g_.polygon(i_), plane_of(mesh_.patches[j]), parts, &front)) {
            parts.clear();
            if (front.n >= 3) parts.push_back(front);
        }
        std::vector<Plane> cuts = row_cuts_;
        if (touch) cuts.insert(cuts.end(), touch->cuts.begin(), touch->cuts.end());
        return regions_of(std::move(parts), cuts);
    }

    /// Convex parts of patch i cut along planes (both sides kept, slivers dropped), as regions:
    /// triangles whole, quads cut across into nearly square ones, larger pieces fanned.
    std::vector<Region> regions_of(std::vector<Polygon3> parts, std::span<const Plane> cuts) const {
        std::vector<Polygon3> next;
        const double whole = glm::length(vector_area(g_.polygon(i_)));
        for (const Plane &h : cuts) {
            const Plane behind{-h.n, -h.d};
            next.clear();
            for (const Polygon3 &p : parts)
                for (const Plane &side : {h, behind}) {
                    Polygon3 q;
                    clip(p.span(), side, 0.0, q);
                    if (q.n >= 3 && glm::length(vector_area(q.span())) > kRelEps * whole) next.push_back(q);
                }
            parts.swap(next);
        }
        std::vector<Region> out;
        for (const Polygon3 &p : parts) {
            if (p.n == 4) {
                // A cut leaves slender quads (a strip 0.05 wide along a 0.33 edge), whose rules
                // see nothing at the scale of their width, where a singular corner's structure
                // is: cut across into nearly square quads.
                const Vector3 u = 0.5 * ((p.v[1] - p.v[0]) + (p.v[2] - p.v[3])), v = 0.5 * ((p.v[3] - p.v[0]) + (p.v[2] - p.v[1]));
                const double lu = glm::length(u), lv = glm::length(v);
                const int m = static_cast<int>(std::clamp(std::round(std::max(lu, lv) / std::max(std::min(lu, lv), 1e-300)), 1.0, 64.0));
                for (int k = 0; k < m; ++k) {
                    const double s0 = double(k) / m, s1 = double(k + 1) / m;
                    auto at = [&](double a, double b) { return (1 - a) * (1 - b) * p.v[0] + a * (1 - b) * p.v[1] + a * b * p.v[2] + (1 - a) * b * p.v[3]; };
                    const std::array<Point3, 4> q = lu >= lv ? std::array{at(s0, 0), at(s1, 0), at(s1, 1), at(s0, 1)}
                                                             : std::array{at(0, s0), at(1, s0), at(1, s1), at(0, s1)};
                    out.push_back(Region::of(q, glm::length(vector_area(q)) / whole));
                }
                continue;
            }
            next.clear();
            fan(p.span(), next);  // a triangle stays whole (the cuts above dropped slivers)
            for (const Polygon3 &t : next) out.push_back(Region::of(t.span(), glm::length(vector_area(t.span())) / whole));
        }
        return out;
    }

    /// Whether some point of the views' fine rule in cell c saw a shadow on A_j: where none did,
    /// the rule equals the unoccluded one (f_j ≤ f0_j at every point, with positive weights).
    bool views_saw_shadow(const Cell &c, std::uint32_t j, Receiver &receiver) {
        const std::array<Region, 4> children = split(c.region);
        for (int m = 0; m < 4; ++m) {
            quadrature::patch_rule(children[m].corners.span(), 2, nodes_);
            double f0 = 0;
            for (const quadrature::Node &node : nodes_) f0 += node.w * receiver.visible_factor(node.x, mesh_.patches[i_].normal, {}, g_);
            if (value_at(c.child_rules[m], j) < f0 * children[m].fraction * (1 - kValueMargin)) return true;
        }
        return false;
    }

    /// The occluders that the shaft from all of patch i to the part of A_j in front of it holds
    /// (`receiver`: that part), kept for the row: choose_views asks for every entry, and the
    /// second level and phase 2 again for some.
    void entry_candidates(std::uint32_t j, const Receiver &receiver, std::vector<std::uint32_t> &out) {
        out.clear();
        if (candidates_of_.empty()) candidates_of_.assign(mesh_.radiating_patches, {0, kUnknown});
        if (auto [first, count] = candidates_of_[j]; count != kUnknown) {
            out.assign(candidate_store_.begin() + first, candidate_store_.begin() + first + count);
            return;
        }
        Polygon3 front;
        clip(g_.polygon(i_), plane_of(mesh_.patches[j]), 0.0, front);
        Shaft shaft;
        // The same as the BVH would give: what reaches into A_j's shaft reaches into its tile's
        // (none there: no shaft to build).
        const std::optional<std::span<const std::uint32_t>> near = front.n >= 3 ? tile_candidates(j, front) : std::nullopt;
        if (front.n >= 3 && !(near && near->empty()) && shaft.build(front.span(), receiver.polygon())) {
            if (!near) g_.bvh.collect(shaft, i_, j, out);
            else
                for (std::uint32_t k : *near)
                    if (k != j && shaft.reaches(g_.polygon(k))) out.push_back(k);
        }
        candidates_of_[j] = {static_cast<std::uint32_t>(candidate_store_.size()), static_cast<std::uint32_t>(out.size())};
        candidate_store_.insert(candidate_store_.end(), out.begin(), out.end());
    }
    static constexpr std::uint32_t kUnknown = 0xffffffffu, kNoTile = 0xfffffffeu;

    /// The blockers in the shaft from patch i's part in front of A_j (`front`) to the part of A_j's
    /// tile (PatchGeometry::tile) in front of patch i, widened by twice its tolerance, found once
    /// per tile and row: they hold every blocker in the shaft to A_j (in the tile's, which holds
    /// it), and most tiles' shafts hold none, so their patches' shafts search no BVH. None where
    /// A_j has no tile or its shaft is flat.
    std::optional<std::span<const std::uint32_t>> tile_candidates(std::uint32_t j, const Polygon3 &front) {
        const int t = g_.tile[j];
        if (t < 0) return std::nullopt;
        if (tile_candidates_of_.empty()) tile_candidates_of_.assign(g_.tile_patches.size(), {0, kUnknown});
        auto &[first, count] = tile_candidates_of_[static_cast<std::size_t>(t)];
        if (count == kUnknown) {
            count = kNoTile;
            const Receiver receiver(g_.tile_polygon[static_cast<std::size_t>(t)], mesh_.patches[j].normal, plane_of(mesh_.patches[i_]));
            Shaft shaft;
            if (!receiver.empty() && shaft.build(front.span(), receiver.polygon())) {
                std::vector<std::uint32_t> found;
                g_.bvh.collect(shaft.widened(2 * shaft.tolerance()), i_, i_, found);
                first = static_cast<std::uint32_t>(tile_store_.size()), count = static_cast<std::uint32_t>(found.size());
                tile_store_.insert(tile_store_.end(), found.begin(), found.end());
            }
        }
        if (count == kNoTile) return std::nullopt;
        return std::span<const std::uint32_t>(tile_store_.data() + first, count);
    }

    /// Σ of the values of entry j's cells whose shafts hold occluders while no point of the views
    /// saw a shadow on A_j (see refine_entry): what such shadows can take away at most.
    double unsampled_shadows(std::uint32_t j, const std::vector<Cell> &cells, const std::vector<std::size_t> &active) {
        if (clear(j)) return 0;
        const Patch &pj = mesh_.patches[j];
        const Plane plane_j = plane_of(pj);
        Receiver receiver(g_.polygon(j), pj.normal, plane_of(mesh_.patches[i_]));
        if (receiver.empty()) return 0;
        bool have_candidates = false;
        std::vector<std::uint32_t> &candidates = candidates_, &occluders = occluders_;
        double bound = 0;
        for (std::size_t k : active) {
            const Cell &c = cells[k];
            const double fine = value_at(c.fine, j);
            if (fine <= 0 || views_saw_shadow(c, j, receiver)) continue;
            if (!have_candidates) {
                entry_candidates(j, receiver, candidates), have_candidates = true;
                if (candidates.empty()) return 0;
            }
            shaft_occluders(g_, c.region.corners.span(), plane_j, receiver.polygon(), candidates, occluders);
            if (!occluders.empty()) bound += fine;
        }
        return bound;
    }

    /// One entry's integral refined alone from the row's final cells: the cell that contributes
    /// most to E_j is split while E_j exceeds the tolerance, f_j coming from Receiver (exact
    /// visibility through the occluders in the cell's shaft to A_j) instead of whole views.
    void refine_entry(std::uint32_t j, const std::vector<Cell> &cells, const std::vector<std::size_t> &active, double tolerance,
                      double &F, double &E) {
        const Patch &pi = mesh_.patches[i_], &pj = mesh_.patches[j];
        const Plane plane_i = plane_of(pi), plane_j = plane_of(pj);
        Receiver receiver(g_.polygon(j), pj.normal, plane_i);
        if (receiver.empty()) return;
        std::vector<std::uint32_t> candidates;
        if (!clear(j)) entry_candidates(j, receiver, candidates);
        struct EntryCell {
            Region region;
            std::vector<std::uint32_t> occluders;
            std::array<double, 4> child_rules;
            double fine, error;
        };
        // `shadowed` is or-ed with whether some point saw an occluder's shadow on A_j.
        auto rule = [&](const Region &r, std::span<const std::uint32_t> occluders, bool &shadowed) {
            quadrature::patch_rule(r.corners.span(), 2, nodes_);
            double sum = 0;
            for (const quadrature::Node &node : nodes_) {
                bool s = false;
                sum += node.w * receiver.visible_factor(node.x, pi.normal, occluders, g_, &s);
                shadowed |= s;
            }
            return sum * r.fraction;
        };
        // A cell whose shaft holds occluders while none of its points sees their shadow on A_j:
        // the shadow falls between the points, and the rules agree on the unoccluded value however
        // much of A_j it hides. The entry lies between 0 and that value, which becomes the cell's
        // error estimate until splits find the shadow or leave it out of the shafts.
        auto unsampled_shadow = [&](EntryCell &e, bool shadowed) {
            if (!shadowed && !e.occluders.empty()) e.error = std::max(e.error, e.fine);
        };
        // Where A_j touches an edge of patch i, f_j has a logarithmic singularity along the contact,
        // and a cell on it can have rules that agree by chance (a cell 0.09 wide: 7.3e-5 apart,
        // 2.8e-4 off). Such a cell counts its whole value as its error until it is at most an
        // eighth of patch i's size.
        const Contact *touch = contact_of(j);
        auto on_contact = [&](EntryCell &e) {
            if (!touch) return;
            const auto c = e.region.corners.span();
            double size = 0;
            for (std::size_t a = 0; a < c.size(); ++a)
                for (std::size_t b = a + 1; b < c.size(); ++b) size = std::max(size, glm::length(c[a] - c[b]));
            if (size > g_.diameter[i_] / 8 && segment_polygon_distance(touch->a, touch->b, c, pi.normal) <= kSceneEps * g_.scene_diagonal)
                e.error = std::max(e.error, e.fine);
        };
        // A new cell over region r: its fine rule (its children's rules, by Receiver) against
        // `coarse` (its own rule, computed here when not given), with the occluders of its shaft
        // among `within`; `shadowed`: whether a given coarse rule's points saw a shadow.
        auto new_cell = [&](const Region &r, std::span<const std::uint32_t> within, std::optional<double> coarse, bool shadowed) {
            EntryCell e{r, {}, {}, 0, 0};
            shaft_occluders(g_, r.corners.span(), plane_j, receiver.polygon(), within, e.occluders);
            if (!coarse) coarse = rule(r, e.occluders, shadowed);
            const std::array<Region, 4> children = split(r);
            for (int m = 0; m < 4; ++m) e.fine += e.child_rules[m] = rule(children[m], e.occluders, shadowed);
            e.error = std::abs(e.fine - *coarse);
            unsampled_shadow(e, shadowed);
            on_contact(e);
            return e;
        };
        std::vector<EntryCell> ecells;
        double value = 0, error = 0;
        std::vector<Polygon3> parts;
        const bool afresh = (touch && !touch->cuts.empty()) || (kinked(j) && !front_part(g_.polygon(i_), plane_j, parts));
        if (afresh) {
            // The views' rules cannot resolve f_j (find_afresh), or A_j's plane cuts patch i
            // elsewhere than along the row's cuts (kinked): the integral starts afresh over
            // pieces of patch i in which f_j has no jump or kink and its singular points are
            // corners (pieces()), and the views' cells are left aside.
            // Each piece is split once whatever its estimates say, as the views' second level
            // is for the entries near patch i: at one piece's 20 points (its own rule's and its
            // quarters') the shadows of nearby blockers can fall between them (a grid wall patch
            // cut by a cube top's plane came out 2.0e-4 off, estimate 7.1e-5).
            const std::vector<Region> roots = pieces(j, touch);
            alone_.push_back({j, static_cast<int>(roots.size()), 0});
            for (const Region &root : roots)
                for (const Region &r : split(root)) {
                    EntryCell e = new_cell(r, candidates, std::nullopt, false);
                    value += e.fine, error += e.error;
                    ecells.push_back(std::move(e));
                }
        } else {
            alone_.push_back({j, 0, 0});
            for (std::size_t k : active) {
                const Cell &c = cells[k];
                EntryCell e{c.region, {}, {}, value_at(c.fine, j), value_at(c.error, j)};
                for (int m = 0; m < 4; ++m) e.child_rules[m] = value_at(c.child_rules[m], j);
                shaft_occluders(g_, c.region.corners.span(), plane_j, receiver.polygon(), candidates, e.occluders);
                if (!e.occluders.empty() && e.fine > 0) unsampled_shadow(e, views_saw_shadow(c, j, receiver));
                on_contact(e);
                value += e.fine, error += e.error;
                ecells.push_back(std::move(e));
            }
        }
        std::vector<std::size_t> heap(ecells.size());
        std::iota(heap.begin(), heap.end(), std::size_t{0});
        auto worse = [&](std::size_t p, std::size_t q) { return ecells[p].error < ecells[q].error || (ecells[p].error == ecells[q].error && p > q); };
        std::make_heap(heap.begin(), heap.end(), worse);
        int regions = static_cast<int>(ecells.size());
        while (!heap.empty() && error > tolerance && regions + 3 <= kMaxRegions) {
            std::pop_heap(heap.begin(), heap.end(), worse);
            const std::size_t worst = heap.back();
            heap.pop_back();
            value -= ecells[worst].fine, error -= ecells[worst].error;
            const std::array<Region, 4> children = split(ecells[worst].region);
            const std::array<double, 4> coarse = ecells[worst].child_rules;
            const std::vector<std::uint32_t> parent = std::move(ecells[worst].occluders);
            for (int m = 0; m < 4; ++m) {
                EntryCell e = new_cell(children[m], parent, coarse[m], false);
                value += e.fine, error += e.error;
                ecells.push_back(std::move(e));
                heap.push_back(ecells.size() - 1);
                std::push_heap(heap.begin(), heap.end(), worse);
            }
            regions += 3;
        }
        // Summed afresh in cell order (the running sums drift by rounding).
        F = 0, E = 0;
        std::sort(heap.begin(), heap.end());
        for (std::size_t k : heap) F += ecells[k].fine, E += ecells[k].error;
        alone_.back().regions = regions;
    }

    /// How entry j of the row was computed (after integrate(); for --debug-pair).
    std::string describe(std::uint32_t j) const {
        std::ostringstream s;
        if (j == i_ || j >= mesh_.radiating_patches || !faces_each_other(mesh_, g_, i_, j)) return "no entry: the patches do not face each other";
        if (far(j)) {
            s << "clear (no blocker in its shaft from patch i) and at least patch i's size away: integrated alone by the\n"
                 "  contour formula at a 3 × 3 Gauss rule over patch i, |Q3 − Q2| (the 2 × 2 rule's difference) as its error";
            return s.str();
        }
        s << (clear(j) ? "clear (no blocker in its shaft from patch i): the contour formula at each of the views' points"
                       : "in the views: the exact visible factor at each of their points");
        s << (near_.empty() || !near_[j] ? ",\n  the first level's (each piece's 2 × 2 rule and its quarters')"
                                         : ",\n  the second level's (each piece's quarters' 2 × 2 rules and their quarters')");
        if (!row_cuts_.empty()) s << "; patch i cut into " << row_pieces().size() << " pieces along " << row_cuts_.size() << " planes of blockers standing on it";
        const auto alone = std::find_if(alone_.begin(), alone_.end(), [&](const Alone &a) { return a.j == j; });
        if (alone == alone_.end()) {
            if (std::find(kink_bounded_.begin(), kink_bounded_.end(), j) != kink_bounded_.end())
                s << ";\n  A_j's plane cuts patch i: each cell it cuts counts max(value, U - value) as its error, U the\n"
                     "  unoccluded factor from the cell's part in front of A_j (kink_bound)";
            return s.str();
        }
        s << ";\n  then refined alone (Receiver: the occluders in each region's shaft, clipped and subtracted),\n  ";
        if (alone->pieces == 0) s << "from the views' regions";
        else {
            s << "afresh over " << alone->pieces << " pieces of patch i (";
            const char *sep = "";
            if (const Contact *c = contact_of(j); c && !c->cuts.empty()) s << sep << "A_j touches part of an edge or chord of patch i", sep = "; ";
            if (kinked(j)) s << sep << "A_j's plane cuts patch i", sep = "; ";
            s << ")";
        }
        s << ", " << alone->regions << " regions at the end";
        return s.str();
    }

    int refined() const { return refined_; }
    std::vector<std::uint32_t> far_entries() const {
        std::vector<std::uint32_t> out;
        for (const RowEntry &e : far_) out.push_back(e.j);
        return out;
    }

    /// Whether entry j's shaft from patch i holds nothing that can block (choose_views).
    bool clear(std::uint32_t j) const { return !clearance_.empty() && clearance_[j] != Clearance::blocked; }
    /// Whether entry j is clear and integrated alone, apart from the views (integrate_far).
    bool far(std::uint32_t j) const { return !clearance_.empty() && clearance_[j] == Clearance::far; }

    int regions() const { return regions_; }

  private:
    const PatchMesh &mesh_;
    const PatchGeometry &g_;
    std::uint32_t i_;
    int refined_ = 0, viewed_ = 0;
    std::vector<Clear> clear_;
    /// An entry's shaft from patch i: holds something that can block (or the entry is not in
    /// the row); holds nothing (the entry in clear_); holds nothing and the entry far enough
    /// that its 2 × 2 and 3 × 3 rules agree (in far_).
    enum class Clearance : std::uint8_t { blocked, clear, far };
    std::vector<Clearance> clearance_;    // per radiating patch (choose_views; empty where it keeps no shafts)
    std::vector<RowEntry> far_;           // integrate_far(), increasing j
    struct Alone {                        // an entry refined alone (refine_entry)
        std::uint32_t j;
        int pieces;   // afresh over this many pieces of patch i; 0: from the views' regions
        int regions;  // regions at the end
    };
    std::vector<Alone> alone_;
    std::vector<std::uint32_t> kink_bounded_;  // kinked entries whose views' cells kink_bound bounded
    std::optional<HemisphereView> view_, near_view_;  // the views' first level and second (integrate_views)
    std::vector<std::uint8_t> near_;                 // per radiating patch: an entry of the second level
    bool whole_second_ = false;                      // every entry takes the second level, in view_
    std::vector<std::uint8_t> sharp_;                // per radiating patch: sharp_shadows (choose_views; empty where it keeps no shafts)
    std::vector<Plane> row_cuts_;          // find_row_cuts()
    std::vector<std::uint8_t> afresh_;     // find_afresh()
    std::vector<std::pair<std::uint32_t, Contact>> contacts_;                         // find_afresh(): contact_of, increasing j
    std::vector<std::uint8_t> include_, in_views_;  // choose_views: the patches the views hold, the entries they give
    std::vector<double> acc_, error_;
    /// Where an entry stands in integrate_views: not (yet) in the row; in it, to take its share
    /// of the phase-2 correction; or refined alone, its value final.
    enum class EntryState : std::uint8_t { absent, in_row, refined_alone };
    std::vector<EntryState> state_;      // per patch
    std::vector<std::uint8_t> in_rule_;  // per patch: in the rule being summed
    std::pair<std::uint32_t, std::uint32_t> lumped_;  // patches given as one entry, at the first (none where first == second)
    std::vector<std::uint8_t> second_wanted_;   // per radiating patch: what the second level's views give (near_, in_views_)
    std::vector<std::uint32_t> touched_, candidates_, occluders_;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> candidates_of_;  // per radiating patch: its entry_candidates in candidate_store_ (kUnknown: not yet asked)
    std::vector<std::uint32_t> candidate_store_;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> tile_candidates_of_;  // per tile: tile_candidates in tile_store_ (kUnknown, kNoTile)
    std::vector<std::uint32_t> tile_store_;
    std::vector<quadrature::Node> nodes_;
    SparseRow seen_;
    int regions_ = 0;
};

}  // namespace

std::vector<RowEntry> hemisphere_row(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const Options &options,
                                     RowDebug *debug, std::pair<std::uint32_t, std::uint32_t> lumped) {
    std::optional<RowIntegrator> integrator;
    integrator.emplace(mesh, g, i, lumped);
    std::optional<std::vector<RowEntry>> row = integrator->integrate(tolerance_of(options));
    if (!row) {  // the lumped entry needs more than the views: the row again with the enclosure's patches one by one
        integrator.emplace(mesh, g, i);
        row = integrator->integrate(tolerance_of(options));
    }
    if (debug) {
        debug->regions = integrator->regions(), debug->refined = integrator->refined();
        debug->far = integrator->far_entries();
        if (debug->entry != RowDebug::kNone) debug->how = integrator->describe(debug->entry);
    }
    return std::move(*row);
}

}  // namespace lambert::formfactor
