// The modified Phong BRDF: energy conservation (directional albedo ≤ 1, = ρ_d + ρ_s at normal
// incidence, by quadrature), reciprocity, both sampling weights unbiased for the albedo, and a
// χ² test of the sampled directions against the mixture pdf.
#include "core/rng.h"
#include "direction_tests.h"
#include "pathtrace/brdf.h"

#include <catch2/catch.hpp>

using namespace lambert;
using pathtrace::Phong;
using pathtrace::PhongSample;

namespace {
Material phong(double rho_d, double rho_s, double n) {
    Material m;
    m.rho = RGB(rho_d);
    m.rho_s = RGB(rho_s);
    m.phong_exponent = n;
    return m;
}

Vector3 direction(double theta) { return {std::sin(theta), 0.0, std::cos(theta)}; }

/// ∫ f(wo, wi) cos θ_i dω_i by quadrature (red channel).
double albedo(const Phong &f, const Vector3 &wo) {
    return test::integrate_sphere([&](const Vector3 &wi) { return wi.z > 0 ? f.eval(wo, wi).x * wi.z : 0.0; }, 40000, 256);
}
}  // namespace

TEST_CASE("phong: energy conserving, exactly reflecting at normal incidence when rho + rho_s = 1", "[brdf]") {
    for (const double n : {1.0, 10.0, 100.0}) {
        const Phong f(phong(0.3, 0.7, n));
        INFO("exponent " << n);
        CHECK(albedo(f, direction(0)) == Approx(1.0).epsilon(2e-3));
        for (const double theta : {0.3, 0.7, 1.1, 1.4}) {
            INFO("theta_o " << theta);
            CHECK(albedo(f, direction(theta)) <= 1.0 + 2e-3);
        }
    }
}

TEST_CASE("phong: reciprocal", "[brdf]") {
    const Phong f(phong(0.2, 0.6, 20));
    Rng rng(7, 1);
    for (int k = 0; k < 1000; ++k) {
        const Vector3 a = glm::normalize(Vector3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform()));
        const Vector3 b = glm::normalize(Vector3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform()));
        REQUIRE(f.eval(a, b).x == Approx(f.eval(b, a).x).epsilon(1e-12));
    }
}

TEST_CASE("phong: the lecture's weights and the mixture weights both estimate the albedo", "[brdf]") {
    for (const double n : {1.0, 20.0}) {
        const Phong f(phong(0.25, 0.6, n));
        const Vector3 wo = direction(0.6);
        const double exact = albedo(f, wo);
        Rng rng(11, static_cast<std::uint64_t>(n));
        const int N = 400000;
        double s1 = 0, s1q = 0, s2 = 0, s2q = 0;
        for (int k = 0; k < N; ++k) {
            const PhongSample s = f.sample(wo, rng.uniform(), {rng.uniform(), rng.uniform()});
            const double a = s.lobe_weight.x, b = s.mixture_weight.x;
            s1 += a, s1q += a * a, s2 += b, s2q += b * b;
        }
        const double m1 = s1 / N, m2 = s2 / N;
        const double se1 = std::sqrt((s1q / N - m1 * m1) / N), se2 = std::sqrt((s2q / N - m2 * m2) / N);
        INFO("exponent " << n << ": albedo " << exact << ", lecture " << m1 << " ± " << se1 << ", mixture " << m2 << " ± " << se2);
        CHECK(std::abs(m1 - exact) < 5 * se1 + 2e-3 * exact);  // 2e-3: the quadrature's own error
        CHECK(std::abs(m2 - exact) < 5 * se2 + 2e-3 * exact);
    }
}

TEST_CASE("phong: sampled directions follow the mixture pdf (chi-squared)", "[brdf]") {
    std::uint64_t seed = 3;
    for (const double n : {1.0, 20.0, 200.0}) {
        for (const double theta : {0.0, 0.8}) {
            const Phong f(phong(0.3, 0.5, n));
            const Vector3 wo = direction(theta);
            Rng choice(seed, 99);
            // Absorbed samples (and glossy ones under the horizon) land in the θ > π/2 bin, whose
            // expected mass is what the pdf leaves over the upper hemisphere.
            auto warp = [&](Point2 u) {
                const PhongSample s = f.sample(wo, choice.uniform(), u);
                return s.lobe == PhongSample::Lobe::absorbed ? Vector3(0, 0, -1) : s.wi;
            };
            INFO("exponent " << n << ", theta_o " << theta);
            CHECK(test::direction_chi2(warp, [&](const Vector3 &wi) { return f.pdf(wo, wi); }, seed++, kPi / 2) > 1e-3);
        }
    }
}
