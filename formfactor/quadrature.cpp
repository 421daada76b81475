#include "formfactor/quadrature.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace lambert::quadrature {

void gauss_legendre(int n, std::vector<double> &nodes, std::vector<double> &weights) {
    nodes.resize(n);
    weights.resize(n);
    for (int i = 0; i < n; ++i) {
        // Root i of P_n on [−1, 1] from Tricomi's initial guess, then Newton.
        double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1;
        for (int iteration = 0; iteration < 100; ++iteration) {
            double p0 = 1, p1 = z;
            for (int k = 2; k <= n; ++k) {
                const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (z * p1 - p0) / (z * z - 1);
            const double step = p1 / dp;
            z -= step;
            if (std::abs(step) < 1e-16) break;
        }
        nodes[i] = 0.5 * (1 - z);  // on [0, 1], ascending
        weights[i] = 1.0 / ((1 - z * z) * dp * dp);  // = ½ · 2/((1−z²)P_n'²)
    }
}

namespace {
struct Rule {
    std::vector<double> t, w;
};
/// Rules of 1 … 16 points, computed once (the form-factor estimators ask for them per pair).
const Rule &cached_rule(int n) {
    static const std::array<Rule, 17> rules = [] {
        std::array<Rule, 17> r;
        for (int k = 1; k <= 16; ++k) gauss_legendre(k, r[k].t, r[k].w);
        return r;
    }();
    return rules.at(static_cast<std::size_t>(n));
}
}  // namespace

void patch_rule(std::span<const Point3> c, int n, std::vector<Node> &out) {
    const Rule &rule = cached_rule(n);
    const std::vector<double> &t = rule.t, &w = rule.w;
    out.clear();
    double total = 0;
    if (c.size() == 3) {
        const Vector3 e1 = c[1] - c[0], e2 = c[2] - c[1];
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b) {
                const double s = t[a], u = t[b];
                out.push_back({c[0] + s * e1 + s * u * e2, w[a] * w[b] * 2.0 * s});
                total += out.back().w;
            }
    } else {
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b) {
                const double u = t[a], v = t[b];
                const Point3 x = (1 - u) * (1 - v) * c[0] + u * (1 - v) * c[1] + u * v * c[2] + (1 - u) * v * c[3];
                const Vector3 du = (1 - v) * (c[1] - c[0]) + v * (c[2] - c[3]);
                const Vector3 dv = (1 - u) * (c[3] - c[0]) + u * (c[2] - c[1]);
                out.push_back({x, w[a] * w[b] * glm::length(glm::cross(du, dv))});
                total += out.back().w;
            }
    }
    for (Node &node : out) node.w /= total;  // exact normalisation: Σ w = 1 (the rule integrates the Jacobian exactly)
}

int separation_order(std::span<const Point3> a, const Point3 &centroid_a, std::span<const Point3> b, const Point3 &centroid_b) {
    // Gauss–Legendre on a converges like (s / 2d)^{2n} for a point-to-polygon integrand whose
    // nearest singularity (the edge of b) is d away, s the patch size. Calibrated on parallel
    // and perpendicular squares (tests/formfactor): these orders reach ~1e-7 relative.
    double gap = 1e300, size = 0;
    for (const Point3 &p : a)
        for (const Point3 &q : b) gap = std::min(gap, glm::length(p - q));
    for (const auto &polygon : {a, b})
        for (std::size_t k = 0; k < polygon.size(); ++k)
            for (std::size_t l = k + 1; l < polygon.size(); ++l) size = std::max(size, glm::length(polygon[k] - polygon[l]));
    if (gap <= 1e-9 * size) return 8;  // sharing a vertex or an edge
    const double rho = glm::length(centroid_a - centroid_b) / size;
    if (rho > 12) return 1;
    if (rho > 6) return 2;
    if (rho > 3) return 3;
    if (rho > 1.5) return 4;
    if (rho > 0.75) return 6;
    return 8;
}

}  // namespace lambert::quadrature
