#include "core/sampling.h"

#include <algorithm>
#include <cmath>

namespace lambert::warp {

namespace {
constexpr double kOneMinusEpsilon = 0x1.fffffffffffffp-1;
double clamp01(double x) { return std::clamp(x, 0.0, kOneMinusEpsilon); }
}  // namespace

Point2 square_to_uniform_disk_concentric(Point2 u) {
    const double x = 2.0 * u.x - 1.0, y = 2.0 * u.y - 1.0;
    if (x == 0 && y == 0) return {0, 0};
    double r, phi;
    if (std::abs(x) > std::abs(y)) {
        r = x;
        phi = (kPi / 4.0) * (y / x);
    } else {
        r = y;
        phi = (kPi / 2.0) - (kPi / 4.0) * (x / y);
    }
    return {r * std::cos(phi), r * std::sin(phi)};
}

Point2 uniform_disk_concentric_to_square(Point2 p) {
    const double r = std::sqrt(p.x * p.x + p.y * p.y);
    double phi = std::atan2(p.y, p.x);
    if (phi < -kPi / 4.0) phi += 2.0 * kPi;  // phi ∈ [−π/4, 7π/4)
    double a, b;
    if (phi < kPi / 4.0) {  // region x > |y|
        a = r;
        b = phi * a / (kPi / 4.0);
    } else if (phi < 3.0 * kPi / 4.0) {  // region y > |x|
        b = r;
        a = -(phi - kPi / 2.0) * b / (kPi / 4.0);
    } else if (phi < 5.0 * kPi / 4.0) {  // region x < −|y|
        a = -r;
        b = (phi - kPi) * a / (kPi / 4.0);
    } else {  // region y < −|x|
        b = -r;
        a = -(phi - 3.0 * kPi / 2.0) * b / (kPi / 4.0);
    }
    return {clamp01(0.5 * (a + 1.0)), clamp01(0.5 * (b + 1.0))};
}

Vector3 square_to_uniform_hemisphere(Point2 u) {
    const double z = u.x;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = 2.0 * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

Point2 uniform_hemisphere_to_square(const Vector3 &w) {
    double phi = std::atan2(w.y, w.x);
    if (phi < 0) phi += 2.0 * kPi;
    return {clamp01(w.z), clamp01(phi / (2.0 * kPi))};
}

Vector3 square_to_cosine_hemisphere(Point2 u) {
    const Point2 d = square_to_uniform_disk_concentric(u);
    const double z = std::sqrt(std::max(0.0, 1.0 - d.x * d.x - d.y * d.y));
    return {d.x, d.y, z};
}

Point2 cosine_hemisphere_to_square(const Vector3 &w) {
    return uniform_disk_concentric_to_square({w.x, w.y});
}

Vector3 square_to_phong_lobe(Point2 u, double exponent) {
    const double cos_alpha = std::pow(u.x, 1.0 / (exponent + 1.0));
    const double sin_alpha = std::sqrt(std::max(0.0, 1.0 - cos_alpha * cos_alpha));
    const double phi = 2.0 * kPi * u.y;
    return {sin_alpha * std::cos(phi), sin_alpha * std::sin(phi), cos_alpha};
}

double square_to_phong_lobe_pdf(const Vector3 &w, double exponent) {
    if (w.z <= 0) return 0.0;
    return (exponent + 1.0) * 0.5 * kInvPi * std::pow(w.z, exponent);
}

Point2 phong_lobe_to_square(const Vector3 &w, double exponent) {
    double phi = std::atan2(w.y, w.x);
    if (phi < 0) phi += 2.0 * kPi;
    return {clamp01(std::pow(std::max(w.z, 0.0), exponent + 1.0)), clamp01(phi / (2.0 * kPi))};
}

Point3 square_to_uniform_triangle(const Point3 &a, const Point3 &b, const Point3 &c, Point2 u) {
    const double su = std::sqrt(u.x);
    const double b0 = 1.0 - su, b1 = u.y * su;
    return b0 * a + b1 * b + (1.0 - b0 - b1) * c;
}

Point2 uniform_triangle_to_square(const Point3 &a, const Point3 &b, const Point3 &c,
                                  const Point3 &p) {
    // Barycentrics from sub-triangle areas (in the triangle's plane).
    const Vector3 n = glm::cross(b - a, c - a);
    const double inv = 1.0 / glm::dot(n, n);
    const double b1 = glm::dot(glm::cross(p - a, c - a), n) * inv;  // weight of b
    const double b2 = glm::dot(glm::cross(b - a, p - a), n) * inv;  // weight of c
    const double b0 = 1.0 - b1 - b2;
    const double su = 1.0 - b0;  // √u₀
    const double u0 = su * su;
    const double u1 = su > 0 ? b1 / su : 0.0;
    return {clamp01(u0), clamp01(u1)};
}

double polygon_area(std::span<const Point3> polygon) {
    return glm::length(vector_area(polygon));
}

namespace {
bool is_parallelogram(std::span<const Point3> q) {
    if (q.size() != 4) return false;
    const double scale = glm::length(q[2] - q[0]) + glm::length(q[3] - q[1]);
    return glm::length((q[0] + q[2]) - (q[1] + q[3])) <= 1e-12 * scale;
}
}  // namespace

Point3 square_to_uniform_polygon(std::span<const Point3> polygon, Point2 u) {
    if (polygon.size() == 3) return square_to_uniform_triangle(polygon[0], polygon[1], polygon[2], u);
    if (is_parallelogram(polygon))
        return polygon[0] + u.x * (polygon[1] - polygon[0]) + u.y * (polygon[3] - polygon[0]);
    // Fan from vertex 0: choose triangle k with probability area_k / area, then rescale u.x.
    const std::size_t n_tri = polygon.size() - 2;
    double total = 0;
    for (std::size_t k = 0; k < n_tri; ++k)
        total += 0.5 * glm::length(glm::cross(polygon[k + 1] - polygon[0], polygon[k + 2] - polygon[0]));
    double target = u.x * total, cdf = 0;
    for (std::size_t k = 0; k < n_tri; ++k) {
        const double a = 0.5 * glm::length(glm::cross(polygon[k + 1] - polygon[0], polygon[k + 2] - polygon[0]));
        if (target < cdf + a || k + 1 == n_tri) {
            const double ux = a > 0 ? clamp01((target - cdf) / a) : 0.0;
            return square_to_uniform_triangle(polygon[0], polygon[k + 1], polygon[k + 2], {ux, u.y});
        }
        cdf += a;
    }
    return polygon[0];  // unreachable
}

Point2 uniform_polygon_to_square(std::span<const Point3> polygon, const Point3 &p) {
    if (polygon.size() == 3) return uniform_triangle_to_square(polygon[0], polygon[1], polygon[2], p);
    if (is_parallelogram(polygon)) {
        const Vector3 e1 = polygon[1] - polygon[0], e2 = polygon[3] - polygon[0];
        // Solve p − v₀ = a e₁ + b e₂ by the normal equations.
        const Vector3 d = p - polygon[0];
        const double g11 = glm::dot(e1, e1), g12 = glm::dot(e1, e2), g22 = glm::dot(e2, e2);
        const double r1 = glm::dot(d, e1), r2 = glm::dot(d, e2);
        const double det = g11 * g22 - g12 * g12;
        return {clamp01((r1 * g22 - r2 * g12) / det), clamp01((g11 * r2 - g12 * r1) / det)};
    }
    const std::size_t n_tri = polygon.size() - 2;
    std::vector<double> area(n_tri);
    double total = 0;
    for (std::size_t k = 0; k < n_tri; ++k) {
        area[k] = 0.5 * glm::length(glm::cross(polygon[k + 1] - polygon[0], polygon[k + 2] - polygon[0]));
        total += area[k];
    }
    // The fan triangle containing p: the one whose barycentrics are all ≥ 0 (least negative).
    std::size_t best = 0;
    double best_min = -1e300;
    for (std::size_t k = 0; k < n_tri; ++k) {
        const Point3 &a = polygon[0], &b = polygon[k + 1], &c = polygon[k + 2];
        const Vector3 n = glm::cross(b - a, c - a);
        const double inv = 1.0 / glm::dot(n, n);
        const double b1 = glm::dot(glm::cross(p - a, c - a), n) * inv;
        const double b2 = glm::dot(glm::cross(b - a, p - a), n) * inv;
        const double m = std::min({1.0 - b1 - b2, b1, b2});
        if (m > best_min) best_min = m, best = k;
    }
    double cdf = 0;
    for (std::size_t k = 0; k < best; ++k) cdf += area[k];
    const Point2 local = uniform_triangle_to_square(polygon[0], polygon[best + 1], polygon[best + 2], p);
    return {clamp01((cdf + local.x * area[best]) / total), local.y};
}

void stratified_2d(int nx, int ny, Rng &rng, std::vector<Point2> &out) {
    out.resize(static_cast<std::size_t>(nx) * ny);
    const double dx = 1.0 / nx, dy = 1.0 / ny;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const double jx = rng.uniform(), jy = rng.uniform();
            out[static_cast<std::size_t>(j) * nx + i] = {clamp01((i + jx) * dx), clamp01((j + jy) * dy)};
        }
}

std::uint32_t permute(std::uint32_t i, std::uint32_t n, std::uint32_t p) {
    if (n <= 1) return 0;
    std::uint32_t w = n - 1;  // a mask covering n − 1; cycle-walk until inside [0, n)
    w |= w >> 1, w |= w >> 2, w |= w >> 4, w |= w >> 8, w |= w >> 16;
    do {
        i ^= p;
        i *= 0xe170893du;
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i *= 0x0929eb3fu;
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i *= 1u | p >> 27;
        i *= 0x6935fa69u;
        i ^= (i & w) >> 11;
        i *= 0x74dcb303u;
        i ^= (i & w) >> 2;
        i *= 0x9e501cc3u;
        i ^= (i & w) >> 2;
        i *= 0xc860a3dfu;
        i &= w;
        i ^= i >> 5;
    } while (i >= n);
    return (i + p) % n;
}

Point2 permuted_stratum(int stratum, int nx, int ny, std::uint32_t key, Rng &rng) {
    const std::uint32_t cell = permute(static_cast<std::uint32_t>(stratum), static_cast<std::uint32_t>(nx * ny), key);
    const double jx = rng.uniform(), jy = rng.uniform();
    return {(static_cast<int>(cell % nx) + jx) / nx, (static_cast<int>(cell / nx) + jy) / ny};
}

}  // namespace lambert::warp
