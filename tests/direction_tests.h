// Tests of direction samplers shared by the sampling and BRDF tests: sphere integrals by
// quadrature and a χ² test of sampled directions against their pdf.
#pragma once

#include "core/math.h"
#include "core/rng.h"
#include "test_util.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace lambert::test {

/// Integral of f over the unit sphere by the midpoint rule in (z, φ) (equal-area cells); fine
/// in z, for lobes as sharp as cos¹⁰⁰.
inline double integrate_sphere(const std::function<double(const Vector3 &)> &f, int nz = 20000, int nphi = 64) {
    double sum = 0;
    for (int i = 0; i < nz; ++i)
        for (int j = 0; j < nphi; ++j) {
            const double z = -1.0 + 2.0 * (i + 0.5) / nz, phi = 2.0 * kPi * (j + 0.5) / nphi;
            const double r = std::sqrt(1 - z * z);
            sum += f({r * std::cos(phi), r * std::sin(phi), z});
        }
    return sum * 4.0 * kPi / (double(nz) * nphi);
}

/// χ² test of a direction warp: bins in (θ, φ) over θ ≤ θ_max, plus one bin for θ > θ_max;
/// expected counts integrate the pdf numerically (pdf · sin θ dθ dφ, fine sub-cells).
inline double direction_chi2(const std::function<Vector3(Point2)> &warp, const std::function<double(const Vector3 &)> &pdf,
                      std::uint64_t seed, double theta_max = kPi) {
    const int nt = 20, nphi = 40, sub_t = 64, sub_p = 4;
    const int n = 400000;
    const int bins = nt * nphi + 1;  // the last bin: θ > θ_max
    std::vector<double> observed(bins, 0.0), expected(bins, 0.0);
    Rng rng(seed, 1);
    for (int k = 0; k < n; ++k) {
        const Vector3 w = warp({rng.uniform(), rng.uniform()});
        const double theta = std::acos(std::clamp(w.z, -1.0, 1.0));
        double phi = std::atan2(w.y, w.x);
        if (phi < 0) phi += 2 * kPi;
        if (theta >= theta_max) {
            observed[bins - 1] += 1;
            continue;
        }
        const int it = std::min(nt - 1, int(theta / theta_max * nt)), ip = std::min(nphi - 1, int(phi / (2 * kPi) * nphi));
        observed[it * nphi + ip] += 1;
    }
    const double dt = theta_max / (nt * sub_t), dp = 2 * kPi / (nphi * sub_p);
    double total = 0;
    for (int it = 0; it < nt; ++it)
        for (int ip = 0; ip < nphi; ++ip) {
            double integral = 0;
            for (int a = 0; a < sub_t; ++a)
                for (int b = 0; b < sub_p; ++b) {
                    const double theta = (it * sub_t + a + 0.5) * dt, phi = (ip * sub_p + b + 0.5) * dp;
                    const Vector3 w{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
                    integral += pdf(w) * std::sin(theta) * dt * dp;
                }
            expected[it * nphi + ip] = n * integral;
            total += integral;
        }
    expected[bins - 1] = n * std::max(0.0, 1.0 - total);
    return test::chi2_p_value(observed, expected);
}

}  // namespace lambert::test
