// Hierarchical radiosity (radiosity/hierarchical.h): the furnace, the links' row sums against
// the oracle's own bounds, agreement with the dense solve on the same patches as ε falls, and
// the same bits for any thread count and on several processes.
#include "formfactor/formfactor.h"
#include "radiosity/hierarchical.h"
#include "radiosity/meshed.h"
#include "radiosity/thread_group.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>

using namespace lambert;
using test::Meshed;

namespace {
radiosity::HierarchicalOptions options(double epsilon, double min_area = 0) {
    radiosity::HierarchicalOptions o;
    o.epsilon = epsilon;
    o.min_area = min_area;
    o.tol = 1e-8;
    o.progress = false;
    return o;
}
}  // namespace

TEST_CASE("hierarchical: furnace box, B = E/(1-rho) on every leaf, energy balances, the links' row sums within the oracle's bounds",
          "[hierarchical]") {
    for (const double h : {HUGE_VAL, 0.25}) {
        INFO("max_edge " << h);
        const Meshed m("furnace_box", h);
        const radiosity::HierarchicalSolution s = radiosity::solve_hierarchical(m.mesh, m.rays, options(1e-2));
        REQUIRE(s.record.converged);
        REQUIRE(s.stats.closure_scaled);  // closed: every probe ray hits the front of a patch
        REQUIRE(s.stats.leaves > m.mesh.radiating_patches);  // the edges' singular kernel splits the patches there
        // |B − B*| ≤ tol ‖E‖ / (1 − ρ) per sweep's change: tol 1e-8, ‖E‖ = √6 (area-weighted), ρ = ½.
        for (Eigen::Index k = 0; k < s.B.rows(); ++k)
            for (int c = 0; c < 3; ++c) REQUIRE(std::abs(s.B(k, c) - 2.0) < 1e-7);
        for (Eigen::Index p = 0; p < s.patch_B.rows(); ++p) REQUIRE(std::abs(s.patch_B(p, 0) - 2.0) < 1e-7);
        const radiosity::EnergyBalance e = radiosity::energy_balance(s, 1.0);
        for (int c = 0; c < 3; ++c) {
            REQUIRE(e.emitted[c] == Approx(6.0));
            REQUIRE(std::abs(e.escaped[c]) < 1e-9);
            REQUIRE(std::abs(e.absorbed[c] - e.emitted[c]) < 1e-6 * e.emitted[c]);
        }
    }
}

TEST_CASE("hierarchical: a furnace of rho 0.9 and 0.99 converges to E/(1-rho), though the coarse links' row sums exceed 1/rho",
          "[hierarchical]") {
    // The first pass's links sum to up to 1.14 per leaf: unscaled, its sweeps grew as
    // (ρ · 1.14)^k and diverged (to 1e15 at ρ = 0.99) before the closure was applied.
    for (const double rho : {0.9, 0.99}) {
        INFO("rho " << rho);
        Scene scene = load_scene("furnace_box");
        for (Surface &s : scene.surfaces) s.material.rho = RGB(rho);
        const Meshed m(std::move(scene), 0.5);
        radiosity::HierarchicalOptions o = options(3e-2);
        o.max_iterations = 100000;
        const radiosity::HierarchicalSolution s = radiosity::solve_hierarchical(m.mesh, m.rays, o);
        REQUIRE(s.record.converged);
        // Each sweep's change is below tol ‖E‖ (tol 1e-8, ‖E‖ = √6) and the error at most that
        // over 1 − ρ: far below 1e-6 of B.
        for (Eigen::Index k = 0; k < s.B.rows(); ++k) REQUIRE(std::abs(s.B(k, 0) * (1 - rho) - 1.0) < 1e-6);
    }
}

TEST_CASE("hierarchical: without the closure, each leaf's row sum misses 1 by no more than its error bound says", "[hierarchical]") {
    // In the furnace every source has B = 2 and every receiver ρ = ½, so a leaf's reflected
    // exitance is off by ρ · 2 · |1 − Σ factors|, which the oracle's bounds summed over the
    // leaf's links must cover (they are what the error estimate promises).
    for (const double epsilon : {1e-1, 1e-2}) {
        INFO("epsilon " << epsilon);
        const Meshed m("furnace_box", 0.25);
        radiosity::HierarchicalOptions o = options(epsilon);
        o.closure = false;
        const radiosity::HierarchicalSolution s = radiosity::solve_hierarchical(m.mesh, m.rays, o);
        int worst = 0;
        double worst_ratio = 0;
        for (Eigen::Index k = 0; k < s.row_sums.rows(); ++k) {
            const double miss = 0.5 * 2.0 * std::abs(1 - s.row_sums(k, 0));
            const double ratio = miss / (s.error_bound[k] + 1e-12);
            if (ratio > worst_ratio) worst_ratio = ratio, worst = static_cast<int>(k);
        }
        INFO("worst leaf " << worst << ": row sum " << s.row_sums(worst, 0) << ", bound " << s.error_bound[worst]);
        REQUIRE(worst_ratio <= 1.0);
    }
}

TEST_CASE("hierarchical: converges to the dense solve on the same patches as epsilon falls (Cornell box, obstructed squares)",
          "[hierarchical]") {
    struct Case {
        const char *scene;
        double h, bound;
    };
    for (const Case c : {Case{"cornell", 100, 1.5e-3}, Case{"obstructed_squares", 0.125, 1.5e-3}}) {
        INFO(c.scene);
        const Meshed m(c.scene, c.h);
        formfactor::Options fo;
        fo.samples = 64;  // hybrid: exact unoccluded factors, 64 shadow rays per Gauss point
        fo.progress = false;
        const formfactor::FormFactors F = formfactor::compute(m.mesh, m.rays, fo);
        radiosity::Options ro;
        ro.tol = 1e-10;
        const radiosity::Solution dense = radiosity::solve(radiosity::make_system(m.mesh, F), ro);
        // No element below the input patches: the hierarchy solves the dense solve's problem.
        std::vector<double> errors;
        for (const double epsilon : {1e-1, 1e-2, 1e-3}) {
            const radiosity::HierarchicalSolution s = radiosity::solve_hierarchical(m.mesh, m.rays, options(epsilon, 1e30));
            REQUIRE(s.stats.leaves == m.mesh.radiating_patches);
            errors.push_back(radiosity::relative_rms_difference(m.mesh, s.patch_B, dense.B));
            std::printf("hierarchical vs dense, %s: epsilon %g, %zu links, relative RMS %.3g\n", c.scene, epsilon, s.stats.links, errors.back());
        }
        REQUIRE(errors[1] < errors[0]);
        REQUIRE(errors[2] < errors[1]);
        REQUIRE(errors[2] < c.bound);
    }
}

TEST_CASE("hierarchical: same bits for 1 and 2 threads", "[hierarchical]") {
    const Meshed m("cornell", 150);
    radiosity::HierarchicalOptions o = options(1e-2);
    o.threads = 1;
    const radiosity::HierarchicalSolution a = radiosity::solve_hierarchical(m.mesh, m.rays, o);
    o.threads = 2;
    const radiosity::HierarchicalSolution b = radiosity::solve_hierarchical(m.mesh, m.rays, o);
    REQUIRE(a.B.rows() == b.B.rows());
    REQUIRE(a.stats.links == b.stats.links);
    REQUIRE(std::memcmp(a.B.data(), b.B.data(), sizeof(double) * a.B.size()) == 0);
    REQUIRE(std::memcmp(a.patch_B.data(), b.patch_B.data(), sizeof(double) * a.patch_B.size()) == 0);
}

namespace {
bool same_bits(const Eigen::MatrixXd &a, const Eigen::MatrixXd &b) {
    return a.rows() == b.rows() && a.cols() == b.cols() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}
}  // namespace

TEST_CASE("hierarchical: on 2 and 3 processes every one gets one process's solution bit for bit, and holds a part of the links",
          "[hierarchical]") {
    struct Case {
        const char *scene;
        double h;
    };
    // Open with blocks (Cornell), closed (the furnace: the closure's scaling), an occluder.
    for (const Case c : {Case{"cornell", 150}, Case{"furnace_box", 0.25}, Case{"obstructed_squares", 0.25}}) {
        const Meshed m(c.scene, c.h);
        const radiosity::HierarchicalOptions o = options(1e-2);
        const radiosity::HierarchicalSolution one = radiosity::solve_hierarchical(m.mesh, m.rays, o);
        for (const std::uint32_t processes : {2u, 3u}) {
            std::vector<radiosity::HierarchicalSolution> solved(processes);
            test::ThreadGroup(processes).run([&](const radiosity::ProcessGroup &member) {
                radiosity::HierarchicalOptions po = o;
                po.sharing = &member;
                solved[member.index()] = radiosity::solve_hierarchical(m.mesh, m.rays, po);
            });
            for (std::uint32_t p = 0; p < processes; ++p) {
                INFO(c.scene << ", " << processes << " processes, process " << p);
                const radiosity::HierarchicalSolution &s = solved[p];
                CHECK(same_bits(s.B, one.B));
                CHECK(same_bits(s.H, one.H));
                CHECK(same_bits(s.row_sums, one.row_sums));
                CHECK(same_bits(s.patch_B, one.patch_B));
                CHECK(s.error_bound == one.error_bound);
                CHECK(s.element_patch == one.element_patch);
                CHECK(s.elements.vertices == one.elements.vertices);
                CHECK(s.record.residuals == one.record.residuals);
                CHECK(s.record.converged == one.record.converged);
                CHECK(s.stats.links_per_pass == one.stats.links_per_pass);
                CHECK(s.stats.refined_per_pass == one.stats.refined_per_pass);
                CHECK(s.stats.links == one.stats.links);
                CHECK(s.stats.element_links == one.stats.element_links);
                CHECK(s.stats.partial == one.stats.partial);
                CHECK(s.stats.hidden == one.stats.hidden);
                CHECK(s.stats.blocked == one.stats.blocked);
                CHECK(s.stats.elements == one.stats.elements);
                CHECK(s.stats.error_estimate == one.stats.error_estimate);
                CHECK(s.stats.row_sum_min == one.stats.row_sum_min);
                CHECK(s.stats.row_sum_max == one.stats.row_sum_max);
                // Each holds its own nodes' links (and the shared clusters'), not all of them.
                CHECK(s.stats.hierarchy_bytes < one.stats.hierarchy_bytes);
            }
        }
    }
}
