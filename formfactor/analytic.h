// Closed-form form factors, each from J. R. Howell, "A Catalog of Radiation Heat Transfer
// Configuration Factors" (case numbers as there), and the exact point-to-polygon factor.
#pragma once

#include "core/math.h"

#include <span>

namespace lambert::analytic {

/// C-11: two parallel, directly opposed a×b rectangles a distance c apart.
/// parallel_rectangles(1, 1, 1) ≈ 0.199825.
double parallel_rectangles(double a, double b, double c);

/// C-14: from a w×l rectangle to an adjoining h×l rectangle at right angles, sharing the edge l.
/// perpendicular_rectangles(1, 1, 1) ≈ 0.200044.
double perpendicular_rectangles(double h, double w, double l);

/// C-41: from a disk of radius r1 to a parallel coaxial disk of radius r2 a distance h away.
/// coaxial_disks(1, 1, 1) ≈ 0.381966.
double coaxial_disks(double r1, double r2, double h);

/// The form factor from a differential area at x (unit normal n) to a planar polygon, one-sided
/// both ways: zero where the polygon turns its back to x; the part of the polygon behind x's
/// tangent plane is clipped off first. Lambert's contour formula (Lambert 1760; Hottel):
///   F = −1/(2π) Σ_k γ_k n · (a_k × a_{k+1}) / |a_k × a_{k+1}|,  a_k = p_k − x,
/// γ_k the angle between a_k and a_{k+1}, vertices counter-clockwise about the polygon's normal.
double point_to_polygon(const Point3 &x, const Normal3 &n, std::span<const Point3> polygon,
                        const Normal3 &polygon_normal);

/// The contour sum alone, for a polygon already entirely in front of x (n·(p − x) ≥ 0 for every
/// corner) and facing it: −1/(2π) Σ_k γ_k n · (a_k × a_{k+1}) / |a_k × a_{k+1}|. Additive over
/// pieces that tile a polygon (their shared edges cancel).
double contour_sum(const Point3 &x, const Normal3 &n, std::span<const Point3> polygon);

}  // namespace lambert::analytic
