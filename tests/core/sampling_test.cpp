// Every warp is checked three ways (as in pbrt's sampling_test.cpp and Mitsuba's warp tests):
// inversion (warp then inverse gives u back), normalisation (the pdf integrates to 1 by
// quadrature), and Pearson's χ² of sampled counts against counts integrated from the pdf.
#include "core/frame.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "direction_tests.h"
#include "test_util.h"

#include <catch2/catch.hpp>

#include <functional>

using namespace lambert;

namespace {

constexpr double kSignificance = 1e-3;  // fixed seeds: the outcome is deterministic
using test::direction_chi2;
using test::integrate_sphere;

// Area of the convex 2D polygon `poly` clipped to the box [x0,x1]×[y0,y1] (Sutherland–Hodgman).
double clipped_area(std::vector<Point2> poly, double x0, double x1, double y0, double y1) {
    auto clip = [&](auto inside, auto intersect) {
        std::vector<Point2> out;
        for (std::size_t k = 0; k < poly.size(); ++k) {
            const Point2 a = poly[k], b = poly[(k + 1) % poly.size()];
            if (inside(b)) {
                if (!inside(a)) out.push_back(intersect(a, b));
                out.push_back(b);
            } else if (inside(a)) {
                out.push_back(intersect(a, b));
            }
        }
        poly = out;
    };
    auto at_x = [](double x) { return [x](Point2 a, Point2 b) { const double t = (x - a.x) / (b.x - a.x); return a + t * (b - a); }; };
    auto at_y = [](double y) { return [y](Point2 a, Point2 b) { const double t = (y - a.y) / (b.y - a.y); return a + t * (b - a); }; };
    clip([&](Point2 p) { return p.x >= x0; }, at_x(x0));
    clip([&](Point2 p) { return p.x <= x1; }, at_x(x1));
    clip([&](Point2 p) { return p.y >= y0; }, at_y(y0));
    clip([&](Point2 p) { return p.y <= y1; }, at_y(y1));
    double a = 0;
    for (std::size_t k = 0; k < poly.size(); ++k) {
        const Point2 p = poly[k], q = poly[(k + 1) % poly.size()];
        a += p.x * q.y - q.x * p.y;
    }
    return 0.5 * std::abs(a);
}

const std::vector<std::vector<Point3>> &test_polygons() {
    static const std::vector<std::vector<Point3>> polys = {
        {{0, 0, 0}, {2, 0, 0}, {0.5, 1.5, 0}},                           // triangle
        {{0, 0, 0}, {2, 0.5, 0}, {2.5, 2, 0}, {0.5, 1.5, 0}},            // parallelogram
        {{0, 0, 0}, {3, 0, 0}, {2, 1, 0}, {1, 1, 0}},                    // trapezoid
        {{0, 0, 0}, {2, -0.5, 0}, {3, 1, 0}, {1.5, 2.5, 0}, {-0.5, 1, 0}},  // convex pentagon
    };
    return polys;
}

}  // namespace

TEST_CASE("warp: concentric disk inverts and is uniform", "[warp]") {
    Rng rng(1, 0);
    for (int k = 0; k < 10000; ++k) {
        const Point2 u{rng.uniform(), rng.uniform()};
        const Point2 p = warp::square_to_uniform_disk_concentric(u);
        REQUIRE(glm::dot(p, p) <= 1.0 + 1e-12);
        const Point2 back = warp::uniform_disk_concentric_to_square(p);
        REQUIRE(std::abs(back.x - u.x) < 1e-9);
        REQUIRE(std::abs(back.y - u.y) < 1e-9);
    }
    // Uniform area: equal-area bins in (r², φ).
    const int nr = 10, nphi = 20, n = 200000;
    std::vector<double> observed(nr * nphi, 0), expected(nr * nphi, double(n) / (nr * nphi));
    Rng r2(2, 0);
    for (int k = 0; k < n; ++k) {
        const Point2 p = warp::square_to_uniform_disk_concentric({r2.uniform(), r2.uniform()});
        double phi = std::atan2(p.y, p.x);
        if (phi < 0) phi += 2 * kPi;
        const int ir = std::min(nr - 1, int(glm::dot(p, p) * nr)), ip = std::min(nphi - 1, int(phi / (2 * kPi) * nphi));
        observed[ir * nphi + ip] += 1;
    }
    REQUIRE(test::chi2_p_value(observed, expected) > kSignificance);
}

TEST_CASE("warp: hemisphere warps invert, normalise and pass χ²", "[warp]") {
    struct Case {
        const char *name;
        std::function<Vector3(Point2)> warp;
        std::function<double(const Vector3 &)> pdf;
        std::function<Point2(const Vector3 &)> inverse;
        double theta_max = kPi;  // the χ² bins cover θ ≤ theta_max, where the mass is
    };
    std::vector<Case> cases = {
        {"uniform hemisphere", warp::square_to_uniform_hemisphere, warp::square_to_uniform_hemisphere_pdf,
         warp::uniform_hemisphere_to_square},
        {"cosine hemisphere", warp::square_to_cosine_hemisphere, warp::square_to_cosine_hemisphere_pdf,
         warp::cosine_hemisphere_to_square},
    };
    for (double n : {1.0, 10.0, 100.0})
        cases.push_back({"phong lobe", [n](Point2 u) { return warp::square_to_phong_lobe(u, n); },
                         [n](const Vector3 &w) { return warp::square_to_phong_lobe_pdf(w, n); },
                         [n](const Vector3 &w) { return warp::phong_lobe_to_square(w, n); },
                         // cosⁿθ ≈ exp(−nθ²/2): beyond 6/√n lies a fraction e⁻¹⁸ of the lobe
                         std::min(kPi / 2, 6.0 / std::sqrt(n))});
    std::uint64_t seed = 10;
    for (const Case &c : cases) {
        INFO(c.name);
        Rng rng(seed++, 0);
        for (int k = 0; k < 10000; ++k) {
            const Point2 u{rng.uniform(), rng.uniform()};
            const Vector3 w = c.warp(u);
            REQUIRE(std::abs(glm::length(w) - 1.0) < 1e-12);
            REQUIRE(w.z >= 0.0);
            if (w.z < 1e-6) continue;  // inverse of the horizon is ill-conditioned
            const Point2 back = c.inverse(w);
            REQUIRE(std::abs(back.x - u.x) < 1e-7);
            REQUIRE(std::abs(back.y - u.y) < 1e-7);
        }
        REQUIRE(integrate_sphere(c.pdf) == Approx(1.0).epsilon(2e-3));
        REQUIRE(direction_chi2(c.warp, c.pdf, seed++, c.theta_max) > kSignificance);
    }
}

TEST_CASE("warp: phong lobe pdf matches the lecture's formula", "[warp]") {
    // pdf = (n+1)/(2π) cos^n α about the lobe axis.
    const Vector3 w = glm::normalize(Vector3(0.3, -0.2, 0.9));
    REQUIRE(warp::square_to_phong_lobe_pdf(w, 20) == Approx(21.0 / (2 * kPi) * std::pow(w.z, 20)));
    REQUIRE(warp::square_to_phong_lobe_pdf(Vector3(0, 0, -1), 20) == 0.0);
}

TEST_CASE("warp: points on polygons invert and are uniform by area", "[warp]") {
    std::uint64_t seed = 100;
    for (const auto &poly : test_polygons()) {
        INFO("polygon with " << poly.size() << " vertices");
        const double area = warp::polygon_area(poly);
        REQUIRE(warp::square_to_uniform_polygon_pdf(poly) * area == Approx(1.0));
        // Inversion, also for the polygon tilted into a general plane.
        const Frame tilt = Frame::from_normal(glm::normalize(Vector3(0.3, -0.5, 0.8)));
        std::vector<Point3> tilted;
        for (const Point3 &p : poly) tilted.push_back(Point3(5, -2, 1) + tilt.to_world(p));
        REQUIRE(warp::polygon_area(tilted) == Approx(area).epsilon(1e-12));
        Rng rng(seed++, 0);
        for (int k = 0; k < 5000; ++k) {
            const Point2 u{rng.uniform(), rng.uniform()};
            const Point3 p = warp::square_to_uniform_polygon(tilted, u);
            const Point2 back = warp::uniform_polygon_to_square(tilted, p);
            REQUIRE(std::abs(back.x - u.x) < 1e-8);
            REQUIRE(std::abs(back.y - u.y) < 1e-8);
        }
        // χ² on a grid over the bounding box, expected counts from exact clipped areas.
        double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
        std::vector<Point2> poly2;
        for (const Point3 &p : poly) {
            x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
            poly2.push_back({p.x, p.y});
        }
        const int nb = 16, n = 200000;
        std::vector<double> observed(nb * nb, 0), expected(nb * nb, 0);
        for (int i = 0; i < nb; ++i)
            for (int j = 0; j < nb; ++j)
                expected[j * nb + i] = n / area * clipped_area(poly2, x0 + (x1 - x0) * i / nb, x0 + (x1 - x0) * (i + 1) / nb,
                                                                 y0 + (y1 - y0) * j / nb, y0 + (y1 - y0) * (j + 1) / nb);
        for (int k = 0; k < n; ++k) {
            const Point3 p = warp::square_to_uniform_polygon(poly, {rng.uniform(), rng.uniform()});
            const int i = std::clamp(int((p.x - x0) / (x1 - x0) * nb), 0, nb - 1);
            const int j = std::clamp(int((p.y - y0) / (y1 - y0) * nb), 0, nb - 1);
            observed[j * nb + i] += 1;
        }
        REQUIRE(test::chi2_p_value(observed, expected) > kSignificance);
    }
}

TEST_CASE("warp: stratified_2d puts one point in each cell", "[warp]") {
    Rng rng(3, 0);
    std::vector<Point2> pts;
    warp::stratified_2d(4, 3, rng, pts);
    REQUIRE(pts.size() == 12);
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 4; ++i) {
            const Point2 p = pts[j * 4 + i];
            REQUIRE(p.x >= i / 4.0);
            REQUIRE(p.x < (i + 1) / 4.0);
            REQUIRE(p.y >= j / 3.0);
            REQUIRE(p.y < (j + 1) / 3.0);
        }
}
