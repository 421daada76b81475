#include "formfactor/analytic.h"

#include <array>
#include <cmath>

namespace lambert::analytic {

double parallel_rectangles(double a, double b, double c) {
    const double X = a / c, Y = b / c;
    const double X2 = X * X, Y2 = Y * Y;
    return 2.0 / (kPi * X * Y) *
           (std::log(std::sqrt((1 + X2) * (1 + Y2) / (1 + X2 + Y2))) + X * std::sqrt(1 + Y2) * std::atan(X / std::sqrt(1 + Y2)) +
            Y * std::sqrt(1 + X2) * std::atan(Y / std::sqrt(1 + X2)) - X * std::atan(X) - Y * std::atan(Y));
}

double perpendicular_rectangles(double h, double w, double l) {
    const double H = h / l, W = w / l;
    const double H2 = H * H, W2 = W * W, S = std::sqrt(H2 + W2);
    const double A = (1 + W2) * (1 + H2) / (1 + W2 + H2);
    const double B = std::pow(W2 * (1 + W2 + H2) / ((1 + W2) * (W2 + H2)), W2);
    const double C = std::pow(H2 * (1 + H2 + W2) / ((1 + H2) * (H2 + W2)), H2);
    return (1 / (kPi * W)) * (W * std::atan(1 / W) + H * std::atan(1 / H) - S * std::atan(1 / S) + 0.25 * std::log(A * B * C));
}

double coaxial_disks(double r1, double r2, double h) {
    const double R1 = r1 / h, R2 = r2 / h;
    const double X = 1 + (1 + R2 * R2) / (R1 * R1);
    return 0.5 * (X - std::sqrt(X * X - 4 * (R2 / R1) * (R2 / R1)));
}

namespace {
/// −1/(2π) Σ_k γ_k n · (a_k × a_{k+1}) / |a_k × a_{k+1}| over the corners a(0) … a(m − 1), relative to x.
template <class Corner>
double contour(std::size_t m, const Normal3 &n, Corner a) {
    double sum = 0;
    Vector3 u = a(m - 1);
    for (std::size_t k = 0; k < m; ++k) {
        const Vector3 v = a(k);
        const Vector3 c = glm::cross(u, v);
        const double sin_len = glm::length(c);
        if (sin_len > 0) sum += angle_over_sine(sin_len, glm::dot(u, v)) * glm::dot(n, c);  // else collinear with x: no angle
        u = v;
    }
    return -sum / (2.0 * kPi);
}
}  // namespace

double point_to_polygon(const Point3 &x, const Normal3 &n, std::span<const Point3> polygon, const Normal3 &polygon_normal) {
    // One-sided target: x must be in front of the polygon's plane.
    if (glm::dot(x - polygon[0], polygon_normal) <= 0) return 0.0;
    // Clip the polygon to x's front half-space n·(p − x) ≥ 0 (Sutherland–Hodgman, one plane).
    constexpr std::size_t kMax = 16;
    std::array<Vector3, kMax> a{};
    std::size_t m = 0;
    const std::size_t k_n = polygon.size();
    for (std::size_t k = 0; k < k_n && m + 2 <= kMax; ++k) {
        const Vector3 p = polygon[k] - x, q = polygon[(k + 1) % k_n] - x;
        const double hp = glm::dot(p, n), hq = glm::dot(q, n);
        if (hp >= 0) a[m++] = p;
        if ((hp >= 0) != (hq >= 0)) a[m++] = p + (hp / (hp - hq)) * (q - p);
    }
    if (m < 3) return 0.0;
    return std::max(0.0, contour(m, n, [&](std::size_t k) { return a[k]; }));
}

double contour_sum(const Point3 &x, const Normal3 &n, std::span<const Point3> polygon) {
    return contour(polygon.size(), n, [&](std::size_t k) { return polygon[k] - x; });
}

}  // namespace lambert::analytic
