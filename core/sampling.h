// Sampling warps: each maps uniform points u ∈ [0,1)² to a domain, with the density of the
// result in the measure its name says, and (where it exists) the inverse map. Directions are
// in a local frame whose z axis is the normal (or the lobe axis). Conventions as Mitsuba's
// warp.h: square_to_X, square_to_X_pdf, X_to_square.
#pragma once

#include "core/math.h"
#include "core/rng.h"

#include <span>
#include <vector>

namespace lambert::warp {

// ---- disk ---------------------------------------------------------------------------------
/// Shirley & Chiu's concentric map of the square onto the unit disk (area-preserving up to π).
Point2 square_to_uniform_disk_concentric(Point2 u);
/// Density per unit area on the unit disk: 1/π.
inline double square_to_uniform_disk_concentric_pdf(Point2 p) {
    return glm::dot(p, p) <= 1.0 ? kInvPi : 0.0;
}
Point2 uniform_disk_concentric_to_square(Point2 p);

// ---- hemisphere -----------------------------------------------------------------------------
/// Uniform direction on the hemisphere z ≥ 0; pdf_solid_angle = 1/(2π).
Vector3 square_to_uniform_hemisphere(Point2 u);
inline double square_to_uniform_hemisphere_pdf(const Vector3 &w) {
    return w.z >= 0 ? 0.5 * kInvPi : 0.0;
}
Point2 uniform_hemisphere_to_square(const Vector3 &w);

/// Cosine-weighted direction (Malley's method: concentric disk lifted to the hemisphere);
/// pdf_solid_angle = cosθ/π.
Vector3 square_to_cosine_hemisphere(Point2 u);
inline double square_to_cosine_hemisphere_pdf(const Vector3 &w) {
    return w.z > 0 ? w.z * kInvPi : 0.0;
}
Point2 cosine_hemisphere_to_square(const Vector3 &w);

/// Phong lobe about the z axis: pdf_solid_angle = (n+1)/(2π) cos^n α over the hemisphere
/// about the axis (cos α = u₀^{1/(n+1)}, φ = 2π u₁; Lafortune & Willems 1994).
Vector3 square_to_phong_lobe(Point2 u, double exponent);
double square_to_phong_lobe_pdf(const Vector3 &w, double exponent);
Point2 phong_lobe_to_square(const Vector3 &w, double exponent);

// ---- surfaces ---------------------------------------------------------------------------------
/// Uniform point on triangle abc (b₀ = 1 − √u₀, b₁ = u₁√u₀); pdf_area = 1/area.
Point3 square_to_uniform_triangle(const Point3 &a, const Point3 &b, const Point3 &c, Point2 u);
/// Inverse of square_to_uniform_triangle for a point in the triangle's plane.
Point2 uniform_triangle_to_square(const Point3 &a, const Point3 &b, const Point3 &c,
                                  const Point3 &p);

/// Uniform point on a planar convex polygon (vertices in order). A parallelogram uses the
/// bilinear map p = v₀ + u₀(v₁−v₀) + u₁(v₃−v₀), which keeps strata square; any other polygon
/// picks a fan triangle by area with u₀ and reuses the rescaled u₀. pdf_area = 1/area.
Point3 square_to_uniform_polygon(std::span<const Point3> polygon, Point2 u);
/// Inverse of square_to_uniform_polygon for a point on the polygon.
Point2 uniform_polygon_to_square(std::span<const Point3> polygon, const Point3 &p);
/// Area of a planar polygon.
double polygon_area(std::span<const Point3> polygon);
/// Density per unit area of square_to_uniform_polygon (and of the triangle warp): 1/area.
inline double square_to_uniform_polygon_pdf(std::span<const Point3> polygon) { return 1.0 / polygon_area(polygon); }

// ---- stratification -----------------------------------------------------------------------------
/// nx·ny jittered points in [0,1)², one uniformly placed in each cell of an nx × ny grid,
/// cells in row-major order. Draws 2·nx·ny numbers from rng.
void stratified_2d(int nx, int ny, Rng &rng, std::vector<Point2> &out);

/// Element i of a pseudo-random permutation of [0, n) chosen by `key` (Kensler, "Correlated
/// Multi-Jittered Sampling", 2013): decorrelates one stratified dimension from another.
std::uint32_t permute(std::uint32_t i, std::uint32_t n, std::uint32_t key);

/// A jittered point in cell permute(stratum, nx·ny, key) of an nx × ny grid over [0,1)²: a
/// further stratified 2-D dimension of sample `stratum` of nx·ny (the pixel's own strata
/// are the film's). Draws two numbers.
Point2 permuted_stratum(int stratum, int nx, int ny, std::uint32_t key, Rng &rng);

}  // namespace lambert::warp
