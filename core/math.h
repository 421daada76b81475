// Vector maths for geometry: GLM double-precision vectors under the names the code reads as.
// Point3, Vector3 and Normal3 are one type; the alias says what a value means.
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <numbers>

namespace lambert {

using Point3 = glm::dvec3;
using Vector3 = glm::dvec3;
using Normal3 = glm::dvec3;
using Point2 = glm::dvec2;
using Vector2 = glm::dvec2;
/// Linear RGB triple: reflectance (dimensionless), exitance (W/m²) or radiance (W/(m²·sr)).
using RGB = glm::dvec3;

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kInvPi = 1.0 / std::numbers::pi;

inline double max_component(const glm::dvec3 &v) { return std::max(v.x, std::max(v.y, v.z)); }
inline double min_component(const glm::dvec3 &v) { return std::min(v.x, std::min(v.y, v.z)); }
inline bool all_finite(const glm::dvec3 &v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

namespace detail {
/// atan(u) for |u| ≤ 1/16 by its series to u¹³: the remainder u¹⁵/15 is below 2⁻⁵⁶/15 of u.
inline double atan_small(double u) {
    const double u2 = u * u;
    return u * (1 + u2 * (-1.0 / 3 + u2 * (1.0 / 5 + u2 * (-1.0 / 7 + u2 * (1.0 / 9 + u2 * (-1.0 / 11 + u2 * (1.0 / 13)))))));
}
/// atan(t) for t in [0, 1]: atan(c) + atan((t − c) / (1 + t c)) about the nearest of the centres
/// c = 1/16, 3/16, …, 15/16, whose (t − c) / (1 + t c) is at most 1/16.
inline double atan_unit(double t) {
    static const std::array<double, 8> atan_centre = [] {
        std::array<double, 8> a{};
        for (int k = 0; k < 8; ++k) a[k] = std::atan((2 * k + 1) / 16.0);
        return a;
    }();
    const int k = std::min(7, static_cast<int>(t * 8));
    const double c = (2 * k + 1) / 16.0;
    return atan_centre[k] + atan_small((t - c) / (1 + t * c));
}
}  // namespace detail

/// atan2(s, d) / s for s > 0: the angle between two vectors over the length of their cross
/// product, as the contour formula weighs each edge. Where the angle is small (t = s / d below
/// 1/8, as for most edges seen from afar) by atan's series to t¹⁴, whose remainder t¹⁶/17 is
/// below 2⁻⁴⁸/17 ≈ 2·10⁻¹⁶ of the result; elsewhere by atan about the nearest of 8 centres in
/// [0, 1] (detail::atan_unit), within a few units in the last place. libm's atan2 was a quarter
/// of the time of `hemisphere` on the louvres.
inline double angle_over_sine(double s, double d) {
    if (d > 8 * s) {
        const double t = s / d, t2 = t * t;
        const double series =
            1 + t2 * (-1.0 / 3 + t2 * (1.0 / 5 + t2 * (-1.0 / 7 + t2 * (1.0 / 9 + t2 * (-1.0 / 11 + t2 * (1.0 / 13 + t2 * (-1.0 / 15)))))));
        return series / d;
    }
    if (!std::isfinite(s) || !std::isfinite(d)) return std::atan2(s, d) / s;
    constexpr double half_pi = std::numbers::pi / 2, pi = std::numbers::pi;
    double angle;
    if (d >= s) angle = detail::atan_unit(s / d);
    else if (d > -s) angle = d >= 0 ? half_pi - detail::atan_unit(d / s) : half_pi + detail::atan_unit(-d / s);
    else angle = pi - detail::atan_unit(s / -d);
    return angle / s;
}

/// The distance from p to the segment [a, b].
inline double segment_distance(const Point3 &p, const Point3 &a, const Point3 &b) {
    const Vector3 d = b - a;
    const double dd = glm::dot(d, d);
    const double t = dd > 0 ? std::clamp(glm::dot(p - a, d) / dd, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * d));
}

/// Vector area of a closed polygon, ½ Σ (p_k − p_0) × (p_{k+1} − p_0): its length is the area of
/// a planar polygon and its direction the normal by the right-hand rule. Additive under
/// subdivision. Taken about the first vertex, so that a polygon far from the origin keeps its
/// digits (about the origin, a unit square 10⁸ out summed terms of 10¹⁶ to 0).
template <class Range>
Vector3 vector_area(const Range &points) {
    Vector3 sum(0.0);
    const auto n = std::size(points);
    if (n == 0) return sum;
    const Vector3 o = points[0];
    for (std::size_t k = 1; k + 1 < n; ++k) sum += glm::cross(points[k] - o, points[k + 1] - o);
    return 0.5 * sum;
}

}  // namespace lambert
