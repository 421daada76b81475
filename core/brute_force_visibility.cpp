#include "core/brute_force_visibility.h"

#include <cmath>
#include <limits>

namespace lambert {

namespace {
// Möller & Trumbore (1997): t of the hit of o + t·d with triangle abc, or −1.
double hit_triangle(const Point3 &o, const Vector3 &d, const Point3 &a, const Point3 &b, const Point3 &c) {
    const Vector3 e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-300) return -1;
    const Vector3 s = o - a;
    const double u = glm::dot(s, p) / det;
    if (u < 0 || u > 1) return -1;
    const Vector3 q = glm::cross(s, e1);
    const double v = glm::dot(d, q) / det;
    if (v < 0 || u + v > 1) return -1;
    return glm::dot(e2, q) / det;
}
}  // namespace

BruteForceVisibility::BruteForceVisibility(std::span<const Point3> vertices,
                                           std::span<const std::array<std::uint32_t, 4>> patches)
    : vertices_(vertices.begin(), vertices.end()), patches_(patches.begin(), patches.end()) {
    Point3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const Point3 &v : vertices_) lo = glm::min(lo, v), hi = glm::max(hi, v);
    const double diagonal = vertices_.empty() ? 0.0 : glm::length(hi - lo);
    epsilon_ = diagonal > 0 ? 1e-5 * diagonal : 1e-9;
}

double BruteForceVisibility::closest(const Point3 &o, const Vector3 &d, double t_min, double t_max,
                                     std::uint32_t ignore_a, std::uint32_t ignore_b, std::uint32_t &patch) const {
    double best = -1;
    for (std::uint32_t i = 0; i < patches_.size(); ++i) {
        if (i == ignore_a || i == ignore_b) continue;
        const auto &v = patches_[i];
        double t = hit_triangle(o, d, vertices_[v[0]], vertices_[v[1]], vertices_[v[2]]);
        if (!(t > t_min && t < t_max) && v[3] != v[2]) t = hit_triangle(o, d, vertices_[v[0]], vertices_[v[2]], vertices_[v[3]]);
        if (t > t_min && t < t_max && (best < 0 || t < best)) best = t, patch = i;
    }
    return best;
}

void BruteForceVisibility::occluded(std::span<const Segment> segments, std::span<std::uint8_t> out) const {
    for (std::size_t k = 0; k < segments.size(); ++k) {
        const Segment &s = segments[k];
        const Vector3 d = s.to - s.from;
        const double length = glm::length(d);
        std::uint32_t patch;
        const double t_min = s.from_patch == kNoPatch ? epsilon_ : 0.0, t_max = s.to_patch == kNoPatch ? length - epsilon_ : length;
        out[k] = length > 2 * epsilon_ && closest(s.from, d / length, t_min, t_max, s.from_patch, s.to_patch, patch) >= 0;
    }
}

void BruteForceVisibility::closest_hits(std::span<const Ray> rays, std::span<Hit> out) const {
    for (std::size_t k = 0; k < rays.size(); ++k) {
        const Ray &r = rays[k];
        std::uint32_t patch = kNoPatch;
        const double t = closest(r.origin, r.direction, r.from_patch == kNoPatch ? epsilon_ : 0.0,
                                 std::numeric_limits<double>::infinity(), r.from_patch, kNoPatch, patch);
        out[k] = t >= 0 ? Hit{patch, t, r.origin + t * r.direction} : Hit{};
    }
}

}  // namespace lambert
