// core/math.h: the contour formula's edge weight atan2(s, d) / s, against libm.
#include "core/math.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

using namespace lambert;

TEST_CASE("angle_over_sine: atan2(s, d) / s within 4 units in the last place, every quadrant and scale", "[math]") {
    std::mt19937_64 random(20261224);
    std::uniform_real_distribution<double> unit(-1, 1);
    const double ulp = std::numeric_limits<double>::epsilon();
    double worst = 0;
    for (int k = 0; k < 1000000; ++k) {
        const double s = std::ldexp(std::abs(unit(random)) + 1e-3, static_cast<int>(40 * unit(random)));
        // d from far below s to far above it, both signs; a third of them near |d| = s.
        const double d = k % 3 == 0 ? s * unit(random) * 1.2 : s * unit(random) * std::pow(10.0, 4 * unit(random));
        const double exact = std::atan2(s, d) / s, got = angle_over_sine(s, d);
        worst = std::max(worst, std::abs(got - exact) / exact);
    }
    INFO("worst relative difference " << worst << " = " << worst / ulp << " ulp");
    CHECK(worst < 4 * ulp);
    // The branches' edges: d = 8 s, d = ±s, d = 0.
    for (const double d : {8.0, 8.0000001, 7.9999999, 1.0, -1.0, 0.0, -0.0, 1e-300, -8.0})
        CHECK(std::abs(angle_over_sine(1.0, d) - std::atan2(1.0, d)) <= 4 * ulp * std::atan2(1.0, d));
    // Infinite d: libm's answer (0 or π/s).
    CHECK(angle_over_sine(1.0, HUGE_VAL) == 0.0);
    CHECK(angle_over_sine(2.0, -HUGE_VAL) == std::atan2(2.0, -HUGE_VAL) / 2.0);
}
