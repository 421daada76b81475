#include "meshing/validate.h"

#include "core/error.h"
#include "core/frame.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <set>
#include <sstream>
#include <tuple>

namespace lambert {

namespace {

std::string fmt(double x) {
    std::ostringstream os;
    os.precision(6);
    os << x;
    return os.str();
}

// The loop's size, for tolerances: its bounding box's diagonal (between its diameter and √3
// times it; linear in the vertices, where the diameter is quadratic).
double diameter(const std::vector<Point3> &loop) {
    Point3 lo = loop[0], hi = loop[0];
    for (const Point3 &p : loop) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    return glm::length(hi - lo);
}

// Orientation of (a, b, c) in 2D: > 0 counter-clockwise.
double orient(Point2 a, Point2 b, Point2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

// Proper or touching intersection of closed segments ab and cd, with tolerance eps on orient.
bool segments_intersect(Point2 a, Point2 b, Point2 c, Point2 d, double eps) {
    const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
    if (((o1 > eps && o2 < -eps) || (o1 < -eps && o2 > eps)) && ((o3 > eps && o4 < -eps) || (o3 < -eps && o4 > eps)))
        return true;
    auto on_segment = [eps](Point2 p, Point2 q, Point2 r, double o) {  // r on pq?
        return std::abs(o) <= eps && r.x >= std::min(p.x, q.x) - 1e-300 && r.x <= std::max(p.x, q.x) &&
               r.y >= std::min(p.y, q.y) && r.y <= std::max(p.y, q.y);
    };
    return on_segment(a, b, c, o1) || on_segment(a, b, d, o2) || on_segment(c, d, a, o3) || on_segment(c, d, b, o4);
}

bool point_in_polygon(Point2 p, const std::vector<Point2> &poly) {
    bool inside = false;
    for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
        if ((poly[i].y > p.y) != (poly[j].y > p.y) &&
            p.x < (poly[j].x - poly[i].x) * (p.y - poly[i].y) / (poly[j].y - poly[i].y) + poly[i].x)
            inside = !inside;
    }
    return inside;
}

void check_loop(const std::vector<Point3> &loop, const std::string &where, const char *what) {
    if (loop.size() < 3)
        throw InputError(where, std::string(what) + " has " + std::to_string(loop.size()) +
                                    " vertices (expected at least 3)");
    // Areas are lengths squared and their tests square them again (a vector area's length): beyond
    // 1e75 that overflows, below 1e-75 it underflows, and every later test would see infinities
    // or zeros (a face "degenerate" or "zero-area" for the wrong reason).
    constexpr double kMaxCoordinate = 1e75, kMinSize = 1e-75;
    for (std::size_t k = 0; k < loop.size(); ++k) {
        if (!all_finite(loop[k]))
            throw InputError(where, std::string(what) + " vertex " + std::to_string(k) +
                                        " is not finite (expected finite coordinates)");
        const double size = std::max({std::abs(loop[k].x), std::abs(loop[k].y), std::abs(loop[k].z)});
        if (size > kMaxCoordinate)
            throw InputError(where, std::string(what) + " vertex " + std::to_string(k) + " has a coordinate of " + fmt(size) +
                                        " (expected coordinates below 1e75 in magnitude: the squares of areas overflow beyond; rescale the "
                                        "coordinates)");
    }
    const double diam = diameter(loop);
    if (diam < kMinSize)
        throw InputError(where, std::string(what) + " spans " + fmt(diam) +
                                    " (expected at least 1e-75 across: the squares of its area underflow below; rescale the coordinates)");
    for (std::size_t k = 0; k < loop.size(); ++k)
        if (glm::length(loop[(k + 1) % loop.size()] - loop[k]) <= 1e-12 * diam)
            throw InputError(where, std::string(what) + " is degenerate: vertices " + std::to_string(k) + " and " +
                                        std::to_string((k + 1) % loop.size()) +
                                        " coincide (expected distinct consecutive vertices)");
}

// The polygon's plane frame; throws if zero-area or non-planar.
Frame plane_frame(const std::vector<Point3> &loop, const std::string &where, Point3 &origin) {
    const Vector3 va = vector_area(loop);
    const double area = glm::length(va);
    const double diam = diameter(loop);
    if (!(area > 1e-12 * diam * diam))
        throw InputError(where, "zero-area face (area " + fmt(area) + "; expected a polygon with non-zero area)");
    const Normal3 n = va / area;
    origin = Point3(0.0);
    for (const Point3 &p : loop) origin += p;
    origin /= static_cast<double>(loop.size());
    double deviation = 0;
    for (const Point3 &p : loop) deviation = std::max(deviation, std::abs(glm::dot(p - origin, n)));
    if (deviation > kPlanarityTolerance * diam)
        throw InputError(where, "non-planar polygon: a vertex is " + fmt(deviation) + " from the plane (" +
                                    fmt(deviation / diam) + " of its size; expected at most " +
                                    fmt(kPlanarityTolerance) + "); split it into planar faces");
    return Frame::from_normal(n);
}

std::vector<Point2> project(const std::vector<Point3> &loop, const Frame &frame, const Point3 &origin) {
    std::vector<Point2> out;
    out.reserve(loop.size());
    for (const Point3 &p : loop) {
        const Vector3 l = frame.to_local(p - origin);
        out.push_back({l.x, l.y});
    }
    return out;
}

// No two edges of the loops meet but neighbours at their shared vertex. A sweep in x: an edge is
// tested only against those whose x-range reaches its own (a disk of 10⁵ segments in well under a
// second, where all pairs took minutes).
void check_simple(const std::vector<std::vector<Point2>> &loops, const std::string &where, double eps) {
    struct Edge {
        std::size_t loop, index;
        double lo, hi;  // x-range
    };
    std::vector<Edge> edges;
    for (std::size_t l = 0; l < loops.size(); ++l)
        for (std::size_t i = 0; i < loops[l].size(); ++i) {
            const Point2 a = loops[l][i], b = loops[l][(i + 1) % loops[l].size()];
            edges.push_back({l, i, std::min(a.x, b.x), std::max(a.x, b.x)});
        }
    std::stable_sort(edges.begin(), edges.end(), [](const Edge &a, const Edge &b) { return a.lo < b.lo; });
    auto ends = [&](const Edge &e) {
        const auto &L = loops[e.loop];
        return std::pair{L[e.index], L[(e.index + 1) % L.size()]};
    };
    std::vector<Edge> active;
    for (const Edge &e : edges) {
        std::erase_if(active, [&](const Edge &o) { return o.hi < e.lo; });
        const auto [a, b] = ends(e);
        for (const Edge &o : active) {
            if (o.loop == e.loop) {  // neighbours share a vertex
                const std::size_t n = loops[e.loop].size(), d = (e.index + n - o.index) % n;
                if (d == 1 || d == n - 1) continue;
            }
            const auto [c, d] = ends(o);
            if (segments_intersect(c, d, a, b, eps)) {
                const Edge &first = std::tie(o.loop, o.index) < std::tie(e.loop, e.index) ? o : e, &second = &first == &o ? e : o;
                auto name = [](const Edge &x) { return (x.loop ? "hole " + std::to_string(x.loop - 1) + " " : "") + "edge " + std::to_string(x.index); };
                throw InputError(where, "self-intersecting polygon: " + name(first) + " meets " + name(second) + " (expected a simple polygon)");
            }
        }
        active.push_back(e);
    }
}

}  // namespace

void validate_polygon(const Polygon &polygon, const std::string &where) {
    check_loop(polygon.outer, where, "face");
    Point3 origin;
    const Frame frame = plane_frame(polygon.outer, where, origin);
    const double diam = diameter(polygon.outer);
    std::vector<std::vector<Point2>> loops{project(polygon.outer, frame, origin)};
    for (std::size_t h = 0; h < polygon.holes.size(); ++h) {
        const std::string what = "hole " + std::to_string(h);
        check_loop(polygon.holes[h], where, what.c_str());
        for (const Point3 &p : polygon.holes[h])
            if (std::abs(glm::dot(p - origin, frame.n)) > kPlanarityTolerance * diam)
                throw InputError(where, what + " is not in the plane of its face (expected coplanar holes)");
        loops.push_back(project(polygon.holes[h], frame, origin));
        for (const Point2 &p : loops.back())
            if (!point_in_polygon(p, loops[0]))
                throw InputError(where, what + " is not inside its face (expected holes inside the outer boundary)");
    }
    if (polygon.outer.size() > 3 || !polygon.holes.empty()) check_simple(loops, where, 1e-12 * diam * diam);
}

void validate_material(const Material &m, const std::string &where) {
    const char *channel[3] = {"red", "green", "blue"};
    for (int c = 0; c < 3; ++c) {
        if (!(m.rho[c] >= 0 && m.rho[c] < 1))
            throw InputError(where, std::string("rho (") + channel[c] + ") is " + fmt(m.rho[c]) +
                                        " (expected a reflectance in [0, 1))");
        if (!(m.rho_s[c] >= 0 && m.rho_s[c] < 1))
            throw InputError(where, std::string("rho_s (") + channel[c] + ") is " + fmt(m.rho_s[c]) +
                                        " (expected a reflectance in [0, 1))");
        if (!(m.E[c] >= 0 && std::isfinite(m.E[c])))
            throw InputError(where, std::string("E (") + channel[c] + ") is " + fmt(m.E[c]) +
                                        " (expected a finite exitance ≥ 0 in W/m²)");
        if (m.rho[c] + m.rho_s[c] > 1)
            throw InputError(where, std::string("rho + rho_s (") + channel[c] + ") is " + fmt(m.rho[c] + m.rho_s[c]) +
                                        " (expected at most 1: energy conservation)");
    }
    if (!(m.phong_exponent >= 0 && std::isfinite(m.phong_exponent)))
        throw InputError(where, "phong_exponent is " + fmt(m.phong_exponent) + " (expected a finite number ≥ 0)");
}

namespace {

/// A face's corners sorted, so that the same corners in any order or orientation compare equal.
std::vector<std::array<double, 3>> corner_key(const Polygon &f) {  // (and so either orientation)
    std::vector<std::array<double, 3>> key;
    key.reserve(f.outer.size());
    for (const Point3 &p : f.outer) key.push_back({p.x, p.y, p.z});
    std::sort(key.begin(), key.end());
    return key;
}

// Coordinates far out for the scene's size (a site in UTM coordinates, millions of metres out)
// keep fewer digits of its geometry: at 10⁸ times its size, 8 of double's 16.
void warn_far_from_origin(const Scene &scene) {
    Point3 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (const Surface &s : scene.surfaces)
        for (const Polygon &f : s.faces)
            for (const Point3 &p : f.outer) lo = glm::min(lo, p), hi = glm::max(hi, p);
    const double size = glm::length(hi - lo), out = std::max(max_component(glm::abs(lo)), max_component(glm::abs(hi)));
    if (size > 0 && out > 1e8 * size)
        std::fprintf(stderr,
                     "%s: warning: the scene lies %s from the origin, %s times its size (%s): its coordinates keep about %.0f of their 16 "
                     "digits for its geometry; move it near the origin\n",
                     scene.source.c_str(), fmt(out).c_str(), fmt(out / size).c_str(), fmt(size).c_str(), std::max(0.0, 16 - std::log10(out / size)));
}

void warn_coincident_faces(const Scene &scene) {
    struct Entry {
        std::uint64_t hash;
        std::uint32_t surface, face;
    };
    std::vector<Entry> entries;
    for (std::size_t s = 0; s < scene.surfaces.size(); ++s)
        for (std::size_t f = 0; f < scene.surfaces[s].faces.size(); ++f) {
            std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the sorted corners' bits
            for (const auto &c : corner_key(scene.surfaces[s].faces[f]))
                for (double x : c) {
                    std::uint64_t bits;
                    const double v = x == 0 ? 0.0 : x;  // −0 and +0 alike
                    std::memcpy(&bits, &v, sizeof bits);
                    h = (h ^ bits) * 1099511628211ull;
                }
            entries.push_back({h, static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(f)});
        }
    std::sort(entries.begin(), entries.end(), [](const Entry &a, const Entry &b) {
        return a.hash != b.hash ? a.hash < b.hash : a.surface != b.surface ? a.surface < b.surface : a.face < b.face;
    });
    auto face = [&](const Entry &e) -> const Polygon & { return scene.surfaces[e.surface].faces[e.face]; };
    auto name = [&](const Entry &e) { return "face " + std::to_string(e.face) + " of surface '" + scene.surfaces[e.surface].name + "'"; };
    std::size_t found = 0;
    constexpr std::size_t kShown = 5;
    for (std::size_t a = 0; a < entries.size(); ++a)
        for (std::size_t b = a + 1; b < entries.size() && entries[b].hash == entries[a].hash; ++b) {
            // The same corners facing the same way; back to back they are a contact (a box's foot
            // on the floor) or a two-sided partition, not a duplicate.
            const Polygon &fa = face(entries[a]), &fb = face(entries[b]);
            if (corner_key(fa) != corner_key(fb) || glm::dot(vector_area(fa.outer), vector_area(fb.outer)) <= 0) continue;
            if (++found <= kShown)
                std::fprintf(stderr, "%s: warning: %s and %s coincide (the same corners): F between them is 0 and rays meet either; remove one\n",
                             scene.source.c_str(), name(entries[a]).c_str(), name(entries[b]).c_str());
        }
    if (found > kShown) std::fprintf(stderr, "%s: warning: %zu more pairs of coincident faces\n", scene.source.c_str(), found - kShown);
}

}  // namespace

void validate_scene(const Scene &scene) {
    std::size_t faces = 0;
    std::set<std::string> names;
    // The emitted power E · A of every surface and of the scene, and the radiosity it can build
    // up to, E / (1 − ρ), must be finite, and so must the squares that residuals and error
    // estimates sum: kMaxPower keeps n · (E A / (1 − ρ))² within double's range for any n a
    // machine can hold.
    constexpr double kMaxPower = 1e150;
    double total = 0;
    const char *channel[3] = {"red", "green", "blue"};
    for (const Surface &s : scene.surfaces) {
        faces += s.faces.size();
        if (!names.insert(s.name).second)
            throw InputError(s.where, "duplicate surface name '" + s.name + "' (expected unique names)");
        double area = 0;
        for (const Polygon &f : s.faces) area += f.area();
        for (int c = 0; c < 3; ++c) {
            const double power = s.material.E[c] * area / (1 - s.material.rho[c]);
            total += power;
            if (!(power <= kMaxPower) || !(total <= kMaxPower))
                throw InputError(s.where, std::string("E (") + channel[c] + ") = " + fmt(s.material.E[c]) + " W/m² over " + fmt(area) +
                                              " of area: the power it can build up to, E · A / (1 − rho), passes " + fmt(kMaxPower) +
                                              (!(power <= kMaxPower) ? "" : " in the scene's sum") +
                                              " (expected a power whose squares a double holds: scale E down, as the solution scales with it)");
        }
    }
    if (faces == 0) throw InputError(scene.source, "scene has no surfaces (expected at least one face)");
    warn_coincident_faces(scene);
    warn_far_from_origin(scene);
}

void validate_camera(const Camera &c, const std::string &where) {
    const auto finite = [](const Vector3 &v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
    if (!finite(c.position)) throw InputError(where + ".position", "expected three finite numbers");
    if (!finite(c.look_at)) throw InputError(where + ".look_at", "expected three finite numbers");
    if (!finite(c.up)) throw InputError(where + ".up", "expected three finite numbers");
    if (glm::length(c.look_at - c.position) == 0) throw InputError(where + ".look_at", "expected a point different from the position");
    if (glm::length(glm::cross(c.look_at - c.position, c.up)) == 0)
        throw InputError(where + ".up", "expected an up vector not parallel to the view direction");
    if (!(c.fov_y_deg > 0 && c.fov_y_deg < 180)) throw InputError(where + ".fov_y_deg", "expected a field of view in (0, 180) degrees");
    if (c.width < 1 || c.width > (1 << 16) || c.height < 1 || c.height > (1 << 16))
        throw InputError(where + ".resolution", "expected a width and height in [1, 65536] pixels");
    if (!(c.aperture_radius >= 0) || !std::isfinite(c.aperture_radius)) throw InputError(where + ".aperture_radius", "expected a finite number >= 0");
    if (!(c.focus_distance >= 0) || !std::isfinite(c.focus_distance)) throw InputError(where + ".focus_distance", "expected a finite number >= 0");
    if (!std::isfinite(c.shutter_open) || !std::isfinite(c.shutter_close) || c.shutter_close < c.shutter_open)
        throw InputError(where + ".shutter", "expected finite open <= close, in seconds");
}

}  // namespace lambert
