// Gauss–Legendre quadrature on patches: the average of f over a planar convex patch as
// Σ_k w_k f(x_k) with Σ_k w_k = 1. A quad uses the bilinear map of the square with its
// Jacobian; a triangle the collapsed (Duffy) map p = a + s(b − a) + s·t(c − b), Jacobian ∝ s.
// An n-point rule per axis integrates polynomials of degree 2n − 1 in each parameter exactly.
#pragma once

#include "core/math.h"

#include <span>
#include <vector>

namespace lambert::quadrature {

struct Node {
    Point3 x;
    double w;  // weight; the weights of a rule sum to 1
};

/// Gauss–Legendre nodes and weights on [0, 1], n ≥ 1 (Newton iteration on P_n, to 1e-15).
void gauss_legendre(int n, std::vector<double> &nodes, std::vector<double> &weights);

/// n × n product rule on a patch of 3 or 4 corners, 1 ≤ n ≤ 16.
void patch_rule(std::span<const Point3> corners, int n, std::vector<Node> &out);

/// Gauss points per axis on polygon a for the unoccluded factor from a to b (exact inner
/// integral), from their separation: centroid distance over the larger diameter.
int separation_order(std::span<const Point3> a, const Point3 &centroid_a, std::span<const Point3> b, const Point3 &centroid_b);

}  // namespace lambert::quadrature
