// Where the lecture's `path` estimator has infinite variance: an emitter that touches a surface
// that reflects and faces it (a corner of the furnace box, a lamp resting on a table). Its light
// sample Le cosθ cosθ' / (r² pdf) at a point a distance a from the contact, toward the emitter,
// has a second moment growing as 1/a², which is not integrable over the receiving surface: the
// mean still converges, but the sample variance, and so every reported σ, says nothing.
#include "pathtrace/integrator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <set>
#include <unordered_map>

namespace lambert::pathtrace {

namespace {

struct Box {
    Point3 lo{HUGE_VAL}, hi{-HUGE_VAL};
};

/// Distance between segments ab and cd (closest points by the clamped parameters).
double segments_distance(const Point3 &a, const Point3 &b, const Point3 &c, const Point3 &d) {
    const Vector3 u = b - a, v = d - c, w = a - c;
    const double uu = glm::dot(u, u), uv = glm::dot(u, v), vv = glm::dot(v, v), uw = glm::dot(u, w), vw = glm::dot(v, w);
    const double den = uu * vv - uv * uv;
    double s = den > 1e-300 ? std::clamp((uv * vw - vv * uw) / den, 0.0, 1.0) : 0.0;
    double t = vv > 0 ? std::clamp((uv * s + vw) / vv, 0.0, 1.0) : 0.0;
    s = uu > 0 ? std::clamp((uv * t - uw) / uu, 0.0, 1.0) : 0.0;
    return glm::length((a + s * u) - (c + t * v));
}

/// Distance from p to the convex planar polygon q (counter-clockwise about normal n).
double polygon_distance(const Point3 &p, std::span<const Point3> q, const Normal3 &n) {
    const double h = glm::dot(p - q[0], n);
    const Point3 foot = p - h * n;
    bool inside = true;
    for (std::size_t k = 0; k < q.size(); ++k)
        if (glm::dot(glm::cross(q[(k + 1) % q.size()] - q[k], foot - q[k]), n) < 0) inside = false;
    if (inside) return std::abs(h);
    double d = HUGE_VAL;
    for (std::size_t k = 0; k < q.size(); ++k) d = std::min(d, segment_distance(p, q[k], q[(k + 1) % q.size()]));
    return d;
}

/// Whether two convex patches touch (are within eps anywhere): a corner of one on the other, or
/// two edges that meet.
bool touch(std::span<const Point3> a, const Normal3 &na, std::span<const Point3> b, const Normal3 &nb, double eps) {
    for (const Point3 &p : a)
        if (polygon_distance(p, b, nb) <= eps) return true;
    for (const Point3 &p : b)
        if (polygon_distance(p, a, na) <= eps) return true;
    for (std::size_t i = 0; i < a.size(); ++i)
        for (std::size_t j = 0; j < b.size(); ++j)
            if (segments_distance(a[i], a[(i + 1) % a.size()], b[j], b[(j + 1) % b.size()]) <= eps) return true;
    return false;
}

bool overlap(const Box &a, const Box &b, double eps) {
    for (int k = 0; k < 3; ++k)
        if (a.lo[k] > b.hi[k] + eps || b.lo[k] > a.hi[k] + eps) return false;
    return true;
}

bool reflects(const Material &m) { return max_component(m.rho) > 0 || max_component(m.rho_s) > 0; }

}  // namespace

std::vector<TouchingPair> touching_emitters(const PatchMesh &mesh) {
    const std::uint32_t n = mesh.radiating_patches;
    std::vector<Box> boxes(n);
    Box scene;
    std::array<Point3, 4> storage;
    for (std::uint32_t i = 0; i < n; ++i) {
        for (const Point3 &p : mesh.corners(i, storage)) {
            boxes[i].lo = glm::min(boxes[i].lo, p), boxes[i].hi = glm::max(boxes[i].hi, p);
            scene.lo = glm::min(scene.lo, p), scene.hi = glm::max(scene.hi, p);
        }
    }
    const double diagonal = glm::length(scene.hi - scene.lo);
    const double eps = 1e-9 * diagonal;  // the mesher's weld tolerance
    // A uniform grid of cells about the mean patch size; each receiver in every cell its box meets.
    double size = 0;
    for (const Box &b : boxes) size += glm::length(b.hi - b.lo);
    const double cell = std::max(size / std::max<std::uint32_t>(n, 1), 1e-6 * diagonal);
    auto cell_of = [&](const Point3 &p) {
        const Vector3 c = glm::floor((p - scene.lo) / cell);
        return std::array<std::int64_t, 3>{static_cast<std::int64_t>(c.x), static_cast<std::int64_t>(c.y), static_cast<std::int64_t>(c.z)};
    };
    auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
        return static_cast<std::uint64_t>(x) * 73856093u ^ static_cast<std::uint64_t>(y) * 19349663u ^ static_cast<std::uint64_t>(z) * 83492791u;
    };
    auto for_cells = [&](const Box &b, auto &&f) {
        const auto lo = cell_of(b.lo - Vector3(eps)), hi = cell_of(b.hi + Vector3(eps));
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
            for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
                for (std::int64_t z = lo[2]; z <= hi[2]; ++z) f(key(x, y, z));
    };
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    for (std::uint32_t j = 0; j < n; ++j)
        if (reflects(mesh.surfaces[mesh.patches[j].surface].material)) for_cells(boxes[j], [&](std::uint64_t k) { grid[k].push_back(j); });

    std::set<std::pair<std::uint32_t, std::uint32_t>> pairs;
    std::array<Point3, 4> storage_j;
    for (std::uint32_t i = 0; i < n; ++i) {
        const Patch &pi = mesh.patches[i];
        if (!mesh.surfaces[pi.surface].material.is_emitter()) continue;
        std::set<std::uint32_t> seen;
        for_cells(boxes[i], [&](std::uint64_t k) {
            const auto it = grid.find(k);
            if (it == grid.end()) return;
            for (std::uint32_t j : it->second) {
                if (j == i || !seen.insert(j).second) continue;
                const Patch &pj = mesh.patches[j];
                if (pairs.count({pi.surface, pj.surface}) || !overlap(boxes[i], boxes[j], eps)) continue;
                // Facing: each centroid in front of the other's plane (coplanar patches, and
                // the two sides of a convex edge, have no singular cosines).
                const auto ci = mesh.corners(i, storage), cj = mesh.corners(j, storage_j);
                if (glm::dot(pj.centroid - ci[0], pi.normal) <= eps || glm::dot(pi.centroid - cj[0], pj.normal) <= eps) continue;
                if (touch(ci, pi.normal, cj, pj.normal, eps)) pairs.insert({pi.surface, pj.surface});
            }
        });
    }
    std::vector<TouchingPair> out;
    for (const auto &[e, r] : pairs) out.push_back({e, r});
    return out;
}

std::string variance_warning(Integrator integrator, const PatchMesh &mesh) {
    if (integrator != Integrator::path) return {};
    const std::vector<TouchingPair> pairs = touching_emitters(mesh);
    if (pairs.empty()) return {};
    std::string list;
    for (std::size_t k = 0; k < pairs.size() && k < 3; ++k)
        list += (k ? ", " : "") + mesh.surfaces[pairs[k].receiver].name + " with " + mesh.surfaces[pairs[k].emitter].name;
    if (pairs.size() > 3) list += " and " + std::to_string(pairs.size() - 3) + " more pairs";
    return "integrator path: emitting surfaces touch surfaces that face them (" + list +
           "), where its light sample has infinite variance: the variances and standard errors it reports are too small there "
           "(the means still converge); integrator path-mis weighs the light and BRDF samples and its error bars hold";
}

}  // namespace lambert::pathtrace
