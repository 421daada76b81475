#include "formfactor/hemisphere/entry_geometry.h"

#include "formfactor/hemisphere/tolerances.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lambert::formfactor::hemisphere {

double RowPatch::rel_eps() const { return kRelEps * diameter; }

double RowPatch::area() const { return glm::length(vector_area(polygon)); }

bool cuts(const Plane &h, std::span<const Point3> polygon, double eps) {
    bool ahead = false, behind = false;
    for (const Point3 &p : polygon) ahead |= h.side(p) > eps, behind |= h.side(p) < -eps;
    return ahead && behind;
}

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

double point_polygon_distance(const Point3 &p, std::span<const Point3> polygon, const Normal3 &n) {
    bool inside = true;
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0, l = polygon.size() - 1; k < polygon.size(); l = k++) {
        inside = inside && glm::dot(glm::cross(n, polygon[k] - polygon[l]), p - polygon[l]) >= 0;
        d = std::min(d, segment_distance(p, polygon[l], polygon[k]));
    }
    return inside ? std::abs(glm::dot(n, p - polygon[0])) : d;
}

std::optional<Chord> chord(const RowPatch &i, const Plane &plane) {
    const double eps = i.rel_eps();
    if (!cuts(plane, i.polygon, eps)) return std::nullopt;
    const auto c = i.polygon;
    Chord cut;
    int n = 0;
    for (std::size_t k = 0, l = c.size() - 1; k < c.size() && n < 2; l = k++) {
        const double sl = plane.side(c[l]), sk = plane.side(c[k]);
        if (std::abs(sk) <= eps) cut[n++] = c[k];
        else if ((sl > eps && sk < -eps) || (sl < -eps && sk > eps)) cut[n++] = c[l] + (sl / (sl - sk)) * (c[k] - c[l]);
    }
    if (n != 2) return std::nullopt;
    return cut;
}

bool stands_on(const RowPatch &i, std::span<const Point3> polygon, const Normal3 &n, const Plane &plane) {
    const std::optional<Chord> cut = chord(i, plane);
    return cut && segment_polygon_distance((*cut)[0], (*cut)[1], polygon, n) <= i.scene_eps;
}

bool on_cut(const RowPatch &i, const Chord &c, std::span<const Plane> cuts) {
    return std::any_of(cuts.begin(), cuts.end(), [&](const Plane &h) { return std::abs(h.side(c[0])) <= i.scene_eps && std::abs(h.side(c[1])) <= i.scene_eps; });
}

bool kinked(const RowPatch &i, const Plane &plane, std::span<const Plane> cuts) {
    if (!hemisphere::cuts(plane, i.polygon, i.rel_eps())) return false;
    const std::optional<Chord> c = chord(i, plane);
    return !c || !on_cut(i, *c, cuts);
}

std::optional<Contact> contact(const RowPatch &i, std::span<const Point3> q, const Plane &plane_j) {
    Contact out;
    const double eps = i.scene_eps;
    const auto c = i.polygon;
    // Patch i's edge on A_j's plane.
    int edge = -1;
    for (std::size_t k = 0, l = c.size() - 1; k < c.size(); l = k++)
        if (std::abs(plane_j.side(c[l])) <= eps && std::abs(plane_j.side(c[k])) <= eps) edge = static_cast<int>(l);
    Point3 a, b;
    if (edge >= 0) a = c[edge], b = c[(edge + 1) % c.size()];
    else if (const std::optional<Chord> cut = chord(i, plane_j)) a = (*cut)[0], b = (*cut)[1];
    else return std::nullopt;
    const Vector3 d = b - a;
    const double dd = glm::dot(d, d);
    // A_j's points on patch i's plane: its corners on it and where its edges cross it.
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t k = 0, l = q.size() - 1; k < q.size(); l = k++) {
        const double sl = i.plane.side(q[l]), sk = i.plane.side(q[k]);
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

std::vector<Plane> foot_sides(std::span<const Point3> foot, const Normal3 &n) {
    std::vector<Plane> sides;
    for (std::size_t k = 0, l = foot.size() - 1; k < foot.size(); l = k++) {
        const Vector3 inward = glm::cross(n, foot[k] - foot[l]);
        const double length = glm::length(inward);
        if (!(length > 0)) continue;
        const Vector3 u = inward / length;
        sides.push_back({u, glm::dot(u, foot[l])});
    }
    return sides;
}

bool under(const Point3 &p, std::span<const Plane> sides, double eps) {
    return std::all_of(sides.begin(), sides.end(), [&](const Plane &h) { return h.side(p) >= -eps; });
}

void drop_under_feet(std::vector<Region> &regions, std::span<const std::vector<Plane>> feet, double eps) {
    if (feet.empty()) return;
    std::erase_if(regions, [&](const Region &r) {
        Point3 centre(0.0);
        for (const Point3 &p : r.corners.span()) centre += p / double(r.corners.n);
        return std::any_of(feet.begin(), feet.end(), [&](const std::vector<Plane> &sides) { return under(centre, sides, eps); });
    });
}

bool meets_solid(const Point3 &a, const Point3 &b, std::span<const Plane> planes, double eps) {
    double lo = 0, hi = 1;  // the part of a + t (b − a) within eps of the inside of every plane
    for (const Plane &h : planes) {
        const double sa = h.side(a) - eps, sb = h.side(b) - eps;
        if (sa > 0 && sb > 0) return false;
        if (sa > 0) lo = std::max(lo, sa / (sa - sb));
        else if (sb > 0) hi = std::min(hi, sa / (sa - sb));
        if (lo > hi) return false;
    }
    return true;
}

bool hides_all(std::span<const Point3> p, std::span<const Point3> q, std::span<const Plane> planes, double eps) {
    for (const Point3 &a : p)
        for (const Point3 &b : q)
            if (!meets_solid(a, b, planes, eps)) return false;
    return true;
}

bool rests_on(const RowPatch &i, std::span<const Point3> polygon, const Normal3 &n) {
    if (!(glm::dot(n, i.normal) < -kSameDirection)) return false;
    if (!std::all_of(polygon.begin(), polygon.end(), [&](const Point3 &p) { return std::abs(i.plane.side(p)) <= i.scene_eps; })) return false;
    // Patch i clipped to the foot's sides: what of it lies under the foot.
    Polygon3 part, next;
    part.n = static_cast<int>(i.polygon.size());
    std::copy(i.polygon.begin(), i.polygon.end(), part.v.begin());
    for (const Plane &h : foot_sides(polygon, n)) {
        if (part.n < 3) return false;
        clip(part.span(), h, 0.0, next);
        part = next;
    }
    return part.n >= 3 && glm::length(vector_area(part.span())) > kRelEps * i.area();
}

namespace {

/// Whether, seen from some point of chord c (in the plane of parallel segments o and r, unit
/// direction d), o's image on r's line overlaps r by more than eps: the hull of its images from
/// the chord's ends, where o and r lie on one side of the point.
bool aligned_along(const Chord &c, const Segment &o, const Segment &r, const Vector3 &d, double eps) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    bool seen = false;
    for (const Point3 &x : c) {
        const Vector3 po = (o.a - x) - glm::dot(o.a - x, d) * d, pr = (r.a - x) - glm::dot(r.a - x, d) * d;
        const double ho = glm::length(po), hr = glm::length(pr);
        if (ho <= eps || hr <= eps) return true;  // x on a line: the chord crosses it (decided as an event)
        if (glm::dot(po, pr) <= 0) continue;      // the lines on either side of x
        const double s = hr / ho;
        for (const Point3 &e : {o.a, o.b}) {
            const double t = glm::dot(x + s * (e - x) - r.a, d);
            lo = std::min(lo, t), hi = std::max(hi, t);
        }
        seen = true;
    }
    if (!seen) return false;
    const double len = glm::dot(r.b - r.a, d);
    return std::min(hi, std::max(0.0, len)) - std::max(lo, std::min(0.0, len)) > eps;
}

}  // namespace

void kink_events(const RowPatch &i, std::span<const Point3> J, std::span<const Segment> occluder_edges, std::span<const Face> faces,
                 std::span<const Plane> known, std::vector<Plane> &out, std::vector<double> *widths) {
    const double eps = i.scene_eps;
    auto push = [&](const Plane &h, double width) {
        out.push_back(h);
        if (widths) widths->push_back(width);
    };
    auto add = [&](const Plane &h) {
        const std::optional<Chord> c = chord(i, h);
        if (c && !on_cut(i, *c, known) && !on_cut(i, *c, out)) push(h, 0);
    };
    auto direction = [](const Segment &s) { return glm::normalize(s.b - s.a); };
    // The plane through two parallel segments (unit direction d), if they are distinct lines.
    auto plane_through = [&](const Segment &o, const Segment &r, const Vector3 &d) -> std::optional<Plane> {
        const Vector3 across = (r.a - o.a) - glm::dot(r.a - o.a, d) * d;
        if (glm::length(across) <= eps) return std::nullopt;  // one line
        const Vector3 n = glm::normalize(glm::cross(d, across));
        return Plane{n, glm::dot(n, o.a)};
    };
    // The plane through segment o's line (unit direction d) and point p, if p is off the line.
    auto plane_with = [&](const Segment &o, const Vector3 &d, const Point3 &p) -> std::optional<Plane> {
        const Vector3 n = glm::cross(d, p - o.a);
        if (glm::length(n) <= eps) return std::nullopt;
        return Plane{glm::normalize(n), glm::dot(glm::normalize(n), o.a)};
    };
    // The distance within patch i's plane from point x on it to where plane h crosses it.
    auto distance_in_patch = [&](const Plane &h, const Point3 &x) {
        const double rate = glm::length(h.n - glm::dot(h.n, i.normal) * i.normal);
        return rate > 0 ? std::abs(h.side(x)) / rate : std::numeric_limits<double>::infinity();
    };
    std::array<Segment, 32> receiver_edges;
    std::array<Vector3, 32> receiver_directions;
    const std::size_t n = std::min<std::size_t>(J.size(), 32);
    for (std::size_t k = 0, l = n - 1; k < n; l = k++) receiver_edges[k] = {J[l], J[k]}, receiver_directions[k] = direction(receiver_edges[k]);
    for (const Segment &o : occluder_edges) {
        const Vector3 d = direction(o);
        for (std::size_t k = 0; k < n; ++k) {
            const Segment &r = receiver_edges[k];
            const double sine = glm::length(glm::cross(d, receiver_directions[k]));
            if (sine > kNearParallel) continue;
            // Parallel: the plane through both; nearly: through o and r's middle, the band
            // between the planes through o and r's ends.
            const bool parallel = sine <= kParallel;
            std::optional<Plane> h, ha, hb;
            if (parallel) h = plane_through(o, r, d);
            else h = plane_with(o, d, 0.5 * (r.a + r.b)), ha = plane_with(o, d, r.a), hb = plane_with(o, d, r.b);
            if (!h || (!parallel && (!ha || !hb))) continue;
            const std::optional<Chord> c = chord(i, *h);
            if (!c || on_cut(i, *c, known) || on_cut(i, *c, out)) continue;
            double width = 0;
            if (!parallel)
                for (const Point3 &x : *c) width = std::max({width, distance_in_patch(*ha, x), distance_in_patch(*hb, x)});
            if (width > kNarrowBand * i.diameter) continue;
            if (aligned_along(*c, o, r, d, eps)) push(*h, width);
        }
    }
    for (const Face &f : faces)
        if (cuts(f.plane, J, eps)) add(f.plane);
}

std::vector<Region> regions_of(const RowPatch &i, std::vector<Polygon3> parts, std::span<const Plane> cuts) {
    std::vector<Polygon3> next;
    const double whole = i.area();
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

std::vector<Region> pieces(const RowPatch &i, std::span<const Plane> cuts) {
    Polygon3 whole;
    whole.n = static_cast<int>(i.polygon.size());
    std::copy(i.polygon.begin(), i.polygon.end(), whole.v.begin());
    return regions_of(i, {whole}, cuts);
}

std::vector<Region> front_pieces(const RowPatch &i, const Plane &plane, std::span<const Plane> row_cuts, const Contact *touch) {
    std::vector<Polygon3> parts;
    Polygon3 front;  // one convex polygon: a quad stays a quad (cut across in regions_of), not a fan
    if (!front_part(i.polygon, plane, parts, &front)) {
        parts.clear();
        if (front.n >= 3) parts.push_back(front);
    }
    std::vector<Plane> cuts(row_cuts.begin(), row_cuts.end());
    if (touch) cuts.insert(cuts.end(), touch->cuts.begin(), touch->cuts.end());
    return regions_of(i, std::move(parts), cuts);
}

}  // namespace lambert::formfactor::hemisphere
