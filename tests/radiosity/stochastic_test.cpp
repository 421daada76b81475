// Stochastic radiosity (radiosity/stochastic.h): the furnace's closed form, per-patch z-scores
// against the dense direct solve (Cornell box, the obstructed squares) as Student's t with
// batches − 1 degrees of freedom predicts, error ∝ rays^(−½), the two estimators against each
// other, and the same bits for any thread count and for rays shared by several processes.
//
// Chance: every run has a fixed seed. A share of patches within kσ is checked against the t
// distribution's probability p with a tolerance of 5 binomial standard errors sqrt(p(1 − p)/n)
// (patches taken as independent); a mean over independent runs against 5 of its standard
// errors, estimated from the runs themselves.
#include "formfactor/formfactor.h"
#include "radiosity/stochastic.h"
#include "radiosity/meshed.h"
#include "radiosity/thread_group.h"

#include <boost/math/distributions/students_t.hpp>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace lambert;
using test::Meshed;

namespace {
radiosity::StochasticOptions options(const std::string &method, std::uint64_t rays, int batches, std::uint64_t seed = 1) {
    radiosity::StochasticOptions o;
    o.method = method;
    o.rays = rays;
    o.batches = batches;
    o.seed = seed;
    o.progress = false;
    return o;
}

/// P(|T| < k) for Student's t with ν degrees of freedom.
double t_within(double k, int nu) {
    const boost::math::students_t t(nu);
    return 2 * boost::math::cdf(t, k) - 1;
}

/// Shares of the z-scores (per patch and channel where the σ is positive) within 1σ and 3σ.
struct Shares {
    double within1 = 0, within3 = 0;
    std::size_t n = 0;
};
template <class Z>
Shares shares(std::size_t patches, Z z) {
    Shares s;
    std::size_t in1 = 0, in3 = 0;
    for (std::size_t i = 0; i < patches; ++i)
        for (int c = 0; c < 3; ++c) {
            const std::optional<double> v = z(i, c);
            if (!v) continue;
            ++s.n;
            in1 += std::abs(*v) < 1;
            in3 += std::abs(*v) < 3;
        }
    s.within1 = double(in1) / double(s.n);
    s.within3 = double(in3) / double(s.n);
    return s;
}

/// Both shares as t with ν degrees of freedom predicts, within 5 binomial standard errors.
void require_calibrated(const Shares &s, int nu) {
    for (const auto &[k, share] : {std::pair{1.0, s.within1}, std::pair{3.0, s.within3}}) {
        const double p = t_within(k, nu), tolerance = 5 * std::sqrt(p * (1 - p) / double(s.n));
        std::printf("  within %gσ: %.4f (t with %d degrees of freedom: %.4f ± %.4f, %zu values)\n", k, share, nu, p, tolerance, s.n);
        REQUIRE(std::abs(share - p) <= tolerance);
    }
}

}  // namespace

TEST_CASE("stochastic: furnace box, every patch within 5 sigma of E/(1-rho), sigma honest over independent runs", "[stochastic]") {
    const Meshed m("furnace_box", 0.25);  // 96 patches; B = 1 / (1 − ½) = 2 W/m² on each
    for (const std::string method : {"stochastic-jacobi", "random-walk"})
        for (const bool control_variate : {true, false}) {
            if (method == "random-walk" && !control_variate) continue;
            INFO(method << (control_variate ? "" : ", no control variate"));
            // One run of 64 batches: t with 63 degrees of freedom is within 5 of 0 but for 2e-6.
            radiosity::StochasticOptions o = options(method, 1 << 21, 64);
            o.control_variate = control_variate;
            const radiosity::StochasticSolution s = radiosity::solve_stochastic(m.mesh, m.rays, o);
            REQUIRE(s.record.converged);
            REQUIRE(s.closed);
            double worst = 0;
            for (Eigen::Index i = 0; i < s.B.rows(); ++i)
                for (int c = 0; c < 3; ++c) {
                    REQUIRE(s.stderr_B(i, c) > 0);
                    worst = std::max(worst, std::abs(s.B(i, c) - 2) / s.stderr_B(i, c));
                }
            std::printf("furnace, %s%s: largest |B - 2| / sigma %.3g, relative error estimate %.3g\n", method.c_str(),
                        control_variate ? "" : " (no control variate)", worst, s.error_estimate);
            REQUIRE(worst < 5);

            // Honest σ: over 40 independent runs of 16 batches, each run's mean of z² over the
            // patches; for t with 15 degrees of freedom E z² = 15/13. The runs are independent,
            // so their mean's standard error comes from their spread.
            const int runs = 40, batches = 16;
            std::vector<double> mean_z2;
            for (int r = 0; r < runs; ++r) {
                radiosity::StochasticOptions ro = options(method, 1 << 17, batches, 100 + std::uint64_t(r));
                ro.control_variate = control_variate;
                const radiosity::StochasticSolution run = radiosity::solve_stochastic(m.mesh, m.rays, ro);
                double sum = 0;
                for (Eigen::Index i = 0; i < run.B.rows(); ++i) {
                    const double z = (run.B(i, 0) - 2) / run.stderr_B(i, 0);  // the channels are equal here
                    sum += z * z;
                }
                mean_z2.push_back(sum / double(run.B.rows()));
            }
            double mean = 0, var = 0;
            for (double v : mean_z2) mean += v / runs;
            for (double v : mean_z2) var += (v - mean) * (v - mean) / (runs - 1);
            const double expected = double(batches - 1) / double(batches - 3), se = std::sqrt(var / runs);
            std::printf("  mean z^2 over %d runs: %.4f ± %.4f (t with %d degrees of freedom: %.4f)\n", runs, mean, se, batches - 1, expected);
            REQUIRE(std::abs(mean - expected) < 5 * se);
        }
}

TEST_CASE("stochastic: against the dense direct solve, z-scores as t predicts, error falls as rays^-1/2, estimate true",
          "[stochastic]") {
    struct Case {
        const char *scene;
        double h;
    };
    for (const Case c : {Case{"cornell", 100}, Case{"obstructed_squares", 0.125}}) {
        INFO(c.scene);
        const Meshed m(c.scene, c.h);
        // The reference: the hemisphere's form factors to 1e-6 a row entry, its own error (the
        // entries' error estimates carried through one gathering) held far below the stochastic σ.
        formfactor::Options fo;
        fo.method = formfactor::Method::hemisphere;
        fo.tolerance = 1e-6;
        fo.progress = false;
        const formfactor::FormFactors F = formfactor::compute(m.mesh, m.rays, fo);
        radiosity::Options ro;
        ro.tol = 1e-12;
        const radiosity::Solution dense = radiosity::solve(radiosity::make_system(m.mesh, F), ro);
        const std::size_t n = m.mesh.radiating_patches;
        radiosity::Radiosity dense_sigma = radiosity::Radiosity::Zero(Eigen::Index(n), 3);
        for (std::size_t i = 0; i < n; ++i) {
            const Material &mat = m.mesh.surfaces[m.mesh.patches[i].surface].material;
            F.for_each_in_row(i, [&](std::size_t j, double, double e) {
                for (int ch = 0; ch < 3; ++ch) dense_sigma(Eigen::Index(i), ch) += std::pow(mat.rho[ch] * e * dense.B(Eigen::Index(j), ch), 2);
            });
        }
        dense_sigma = dense_sigma.cwiseSqrt();

        for (const std::string method : {"stochastic-jacobi", "random-walk"}) {
            INFO(method);
            const int batches = 16;
            std::vector<double> errors, estimates;
            for (const std::uint64_t rays : {std::uint64_t(1) << 19, std::uint64_t(1) << 21}) {
                const radiosity::StochasticSolution s = radiosity::solve_stochastic(m.mesh, m.rays, options(method, rays, batches));
                errors.push_back(radiosity::relative_rms_difference(m.mesh, s.B, dense.B));
                estimates.push_back(s.error_estimate);
                std::printf("%s, %s, %zu patches, %.3g rays: relative RMS error %.4g, estimated %.4g\n", c.scene, method.c_str(), n,
                            double(s.rays), errors.back(), estimates.back());
                double reference_share = 0;
                const Shares z = shares(n, [&](std::size_t i, int ch) -> std::optional<double> {
                    const auto row = Eigen::Index(i);
                    if (!(s.stderr_B(row, ch) > 0)) return std::nullopt;  // nothing reaches it in that channel
                    reference_share = std::max(reference_share, dense_sigma(row, ch) / s.stderr_B(row, ch));
                    return (s.B(row, ch) - dense.B(row, ch)) / s.stderr_B(row, ch);
                });
                std::printf("  the reference's own error: at most %.3g of the stochastic sigma; %zu patches unreached\n", reference_share,
                            s.unreached);
                // A value left out above (σ = 0 with ρ > 0) is a patch the solution says no ray reached.
                REQUIRE(z.n + 3 * s.unreached >= 3 * n - 3 * std::size_t(std::count_if(m.mesh.patches.begin(), m.mesh.patches.begin() + n,
                                                                                   [&](const Patch &p) { return max_component(m.mesh.surfaces[p.surface].material.rho) == 0; })));
                REQUIRE(reference_share < 0.2);
                require_calibrated(z, batches - 1);
            }
            // 4× the rays, half the error; the relative RMS over n patches has a relative
            // spread of about 1/sqrt(2n) each, so 5 of those (both runs) bound the ratio.
            const double spread = 5 * std::sqrt(2.0) / std::sqrt(2.0 * double(n));
            REQUIRE(errors[0] / errors[1] > 2 * (1 - spread));
            REQUIRE(errors[0] / errors[1] < 2 * (1 + spread));
            // The estimate is the error's: a sum of n squares of t-distributed errors each.
            for (std::size_t k = 0; k < errors.size(); ++k) REQUIRE(std::abs(estimates[k] / errors[k] - 1) < spread);
        }
    }
}

TEST_CASE("stochastic: stochastic Jacobi and the random walk agree within their combined sigma", "[stochastic]") {
    const Meshed m("cornell", 100);
    const int batches = 16;
    const radiosity::StochasticSolution a = radiosity::solve_stochastic(m.mesh, m.rays, options("stochastic-jacobi", 1 << 22, batches));
    const radiosity::StochasticSolution b = radiosity::solve_stochastic(m.mesh, m.rays, options("random-walk", 1 << 22, batches, 7));
    const Shares z = shares(m.mesh.radiating_patches, [&](std::size_t i, int c) -> std::optional<double> {
        const auto row = Eigen::Index(i);
        const double sigma = std::hypot(a.stderr_B(row, c), b.stderr_B(row, c));
        if (!(sigma > 0)) return std::nullopt;
        return (a.B(row, c) - b.B(row, c)) / sigma;
    });
    std::printf("stochastic Jacobi against the random walk, cornell, %u patches:\n", m.mesh.radiating_patches);
    // The difference of two t variables with 15 degrees of freedom each, over the root of the
    // sum of their squared scales: closer to normal than either; t with 15 is the wider bound.
    const double p3 = t_within(3, batches - 1), normal3 = std::erf(3 / std::sqrt(2.0));
    const double tolerance = 5 * std::sqrt(p3 * (1 - p3) / double(z.n));
    std::printf("  within 3σ: %.4f (between t's %.4f and the normal's %.4f, ± %.4f)\n", z.within3, p3, normal3, tolerance);
    REQUIRE(z.within3 >= p3 - tolerance);
    REQUIRE(z.within3 <= std::min(1.0, normal3 + tolerance));
    const double p1 = t_within(1, batches - 1), normal1 = std::erf(1 / std::sqrt(2.0));
    const double tolerance1 = 5 * std::sqrt(normal1 * (1 - normal1) / double(z.n));
    std::printf("  within 1σ: %.4f (between t's %.4f and the normal's %.4f, ± %.4f)\n", z.within1, p1, normal1, tolerance1);
    REQUIRE(z.within1 >= std::min(p1, normal1) - tolerance1);
    REQUIRE(z.within1 <= std::max(p1, normal1) + tolerance1);
}

TEST_CASE("stochastic: the same bits for 1 and 2 threads", "[stochastic]") {
    const Meshed m("cornell", 150);
    for (const std::string method : {"stochastic-jacobi", "random-walk"}) {
        radiosity::StochasticOptions o = options(method, 1 << 20, 4);
        o.threads = 1;
        const radiosity::StochasticSolution a = radiosity::solve_stochastic(m.mesh, m.rays, o);
        o.threads = 2;
        const radiosity::StochasticSolution b = radiosity::solve_stochastic(m.mesh, m.rays, o);
        INFO(method);
        REQUIRE(a.B == b.B);
        REQUIRE(a.stderr_B == b.stderr_B);
        REQUIRE(a.rays == b.rays);
    }
}


TEST_CASE("stochastic: rays shared by several processes give one process's solution, bit for bit", "[stochastic]") {
    const Meshed m("cornell", 150);
    for (const std::string method : {"stochastic-jacobi", "random-walk"}) {
        const radiosity::StochasticOptions o = options(method, 1 << 20, 4);
        const radiosity::StochasticSolution one = radiosity::solve_stochastic(m.mesh, m.rays, o);
        constexpr std::uint32_t processes = 3;
        std::vector<radiosity::StochasticSolution> solved(processes);
        test::ThreadGroup(processes).run([&](const radiosity::ProcessGroup &member) {
            radiosity::StochasticOptions po = o;
            po.sharing = &member;
            solved[member.index()] = radiosity::solve_stochastic(m.mesh, m.rays, po);
        });
        for (std::uint32_t p = 0; p < processes; ++p) {
            INFO(method << ", process " << p);
            CHECK(solved[p].B == one.B);
            CHECK(solved[p].stderr_B == one.stderr_B);
            CHECK(solved[p].H == one.H);
            CHECK(solved[p].rays == one.rays);
            CHECK(solved[p].lost_share == one.lost_share);
            CHECK(solved[p].record.converged == one.record.converged);
        }
    }
}
