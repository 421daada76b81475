// The `hemisphere` estimator (whole rows by exact hidden-surface removal from each Gauss point).
// Checked against closed forms (the analytic scenes, a fully hidden pair, half a midplane, a
// small block whose shadow falls between every point of the views, a panel standing across a
// patch), per point against ray casting (the patch the tree says a direction meets is the one
// the ray hits first, with closed shells' back faces left out) and against Receiver (the
// integrand of the entries refined alone), against the independent `adaptive` estimator on an obstructed room, and
// for closure: each point's factors tile what it sees, so every row of a closed enclosure sums to
// 1 up to rounding, whatever the tolerance, entries refined alone included.
#include "core/brute_force_visibility.h"
#include "core/frame.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "formfactor/analytic.h"
#include "formfactor/estimators.h"
#include "formfactor/hemisphere/view.h"
#include "formfactor/quadrature.h"
#include "formfactor/receiver.h"
#include "formfactor/shaft.h"
#include "formfactor_runs.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <map>
#include <numbers>
#include <bit>
#include <sstream>

using namespace lambert;
using formfactor::Method;

namespace {

using Run = test::FormFactorRun;
using test::room_with_cubes;
using test::room_with_turned_solids;
using test::run_method;
using test::squares_with;
using test::surface_index;

double max_row_error(const formfactor::FormFactors &F) {
    double worst = 0;
    for (std::size_t i = 0; i < F.size(); ++i) {
        double sum = 0;
        F.for_each_in_row(i, [&](std::size_t, double f, double) { sum += f; });
        worst = std::max(worst, std::abs(sum - 1));
    }
    return worst;
}

}  // namespace

TEST_CASE("hemisphere: 1e-5 relative on every closed-form case, obstructed included", "[formfactor][hemisphere]") {
    for (const test::ClosedFormCase &c : test::closed_form_cases())
        for (double h : {0.5, 0.34}) {
            const Run r = run_method(load_scene(c.scene), Method::hemisphere, h, 1e-6);
            const int G = surface_index(r.S, c.from), H = surface_index(r.S, c.to);
            const double F = r.S.F(G, H), E = r.S.E(G, H);
            INFO(c.scene << " " << c.from << "→" << c.to << " at h = " << h << ": " << F << " (error estimate " << E << "), exact "
                         << c.exact << ", relative error " << (F - c.exact) / c.exact);
            REQUIRE(std::abs(F - c.exact) < 1e-5 * c.exact);
            REQUIRE(std::abs(F - c.exact) <= E);  // the estimate bounds the error it reports
        }
}

TEST_CASE("hemisphere: each point's factors tile what it sees: closed rows sum to 1 at any tolerance", "[formfactor][hemisphere]") {
    // The closed cube at a coarse tolerance (the entries are only good to it) and the room with
    // four floating cubes: every row sums to 1 up to 1e-6. (The room's rows sum to 1 within
    // 2.2e-8; with its walls in the trees, a few points in a thousand came out short by up to
    // 3.3e-7 of their hemisphere and the rows within 5e-8: a leaf can hold a smaller polygon than
    // its region, see the design notes.) At a tight tolerance entries are refined alone, and
    // what they change goes back onto the row's other entries: the sum stays.
    const Run cube = run_method(load_scene("furnace_box"), Method::hemisphere, 0.34, 1e-1);
    INFO("furnace box: max |row sum − 1| = " << max_row_error(cube.F));
    REQUIRE(max_row_error(cube.F) < 1e-9);
    const Run tight = run_method(load_scene("furnace_box"), Method::hemisphere, 0.34, 1e-6);
    const formfactor::PatchGeometry g(tight.mesh);
    int refined = 0;
    for (std::uint32_t i = 0; i < tight.mesh.radiating_patches; ++i) {
        formfactor::RowDebug debug;
        formfactor::hemisphere_row(tight.mesh, g, i, {.method = Method::hemisphere, .tolerance = 1e-6}, &debug);
        refined += debug.refined;
    }
    INFO("furnace box at 1e-6: " << refined << " entries refined alone, max |row sum − 1| = " << max_row_error(tight.F));
    REQUIRE(refined > 0);
    REQUIRE(max_row_error(tight.F) < 1e-9);
    double least = 0;  // what goes back onto the other entries never takes one below 0
    for (const Run *r : {&tight, &cube})
        for (std::size_t i = 0; i < r->F.size(); ++i) r->F.for_each_in_row(i, [&](std::size_t, double f, double) { least = std::min(least, f); });
    REQUIRE(least == 0.0);
    const Run room = run_method(room_with_cubes(), Method::hemisphere, 1.5, 1e-2);
    INFO("room with cubes: max |row sum − 1| = " << max_row_error(room.F));
    REQUIRE(max_row_error(room.F) < 1e-6);
}

TEST_CASE("hemisphere: an obstruction is exactly as large as what it hides", "[formfactor][hemisphere]") {
    const double open = analytic::parallel_rectangles(1, 1, 1);
    // A unit square midway, or anywhere between the squares: every segment crosses it, F = 0.
    REQUIRE(run_method(squares_with(0, 1, 0, 1, 0.5), Method::hemisphere, 0.5, 1e-6).S.F(0, 1) == 0.0);
    REQUIRE(run_method(squares_with(0, 1, 0, 1, 0.2), Method::hemisphere, 0.5, 1e-6).S.F(0, 1) == 0.0);
    // Half of the midplane hides exactly half of F (mirror symmetry x ↦ 1 − x).
    const Run half = run_method(squares_with(0, 0.5, 0, 1, 0.5), Method::hemisphere, 0.5, 1e-6);
    INFO("half: " << half.S.F(0, 1) << ", exact " << open / 2);
    REQUIRE(std::abs(half.S.F(0, 1) - open / 2) < 1e-5 * open / 2);
}

TEST_CASE("hemisphere: a shadow that falls between every point of the views is found", "[formfactor][hemisphere]") {
    // A 0.04-wide square hovers 0.01 above the middle of the bottom square, which is meshed into
    // 4 × 4 patches. The block hides part of the top square only from the points of
    // [0.4747, 0.5253]², and the views' points on the four patches around the middle have
    // coordinates 0.276, 0.303, 0.349, 0.401, 0.447, 0.474 (and their mirror images): no view sees
    // its shadow, and each of those entries' rules agree on the open value. Both guards are needed:
    // the views' estimates are within the tolerance (the first phase must flag the entries), and
    // refining them alone must not trust rules that still miss the shadow. Exact:
    // F = F_open − ∫ F(x → H(x)) dx, H(x) the block's central projection from x onto the top (an
    // axis-aligned square, clipped to it), by the midpoint rule over the points it hides anything from.
    const double a = 0.48, b = 0.52, h = 0.01;
    const Point3 up(0, 0, 1);
    auto deficit = [&](int m) {
        const double lo = (a - h) / (1 - h), hi = b / (1 - h), step = (hi - lo) / m;
        double sum = 0;
        for (int p = 0; p < m; ++p)
            for (int q = 0; q < m; ++q) {
                const Point3 x(lo + (p + 0.5) * step, lo + (q + 0.5) * step, 0);
                const double u0 = std::max(0.0, x.x + (a - x.x) / h), u1 = std::min(1.0, x.x + (b - x.x) / h);
                const double v0 = std::max(0.0, x.y + (a - x.y) / h), v1 = std::min(1.0, x.y + (b - x.y) / h);
                if (u1 <= u0 || v1 <= v0) continue;
                const std::array<Point3, 4> hidden{Point3(u0, v0, 1), Point3(u0, v1, 1), Point3(u1, v1, 1), Point3(u1, v0, 1)};
                sum += analytic::point_to_polygon(x, up, hidden, -up) * step * step;
            }
        return sum;
    };
    const double d100 = deficit(100), d200 = deficit(200);
    const double tolerance = 3e-5;
    INFO("deficit " << d200 << " (" << d100 << " at half the resolution)");
    REQUIRE(std::abs(d200 - d100) < tolerance / 10);  // the midpoint rule has converged far below the tolerance
    REQUIRE(d200 > 10 * tolerance);                   // a rule that misses the shadow is far outside it
    const double exact = analytic::parallel_rectangles(1, 1, 1) - d200;
    const Run r = run_method(squares_with(a, b, a, b, h), Method::hemisphere, 0.25, tolerance);  // entries within 3e-5: so is their mean
    const double F = r.S.F(0, 1);
    INFO("F " << F << " (error estimate " << r.S.E(0, 1) << "), exact " << exact);
    REQUIRE(std::abs(F - exact) < tolerance);
}

TEST_CASE("hemisphere: a panel standing across a patch where the factor jumps", "[formfactor][hemisphere]") {
    // A unit panel stands on the unit floor along x = 0.4, facing +x. The floor is meshed into
    // triangles with the ends of the panel's foot among their corners, and three of them reach
    // across the foot line. From behind it f = 0; in front it rises at once to ½ (the panel fills
    // half the hemisphere at its foot): a jump inside the views' cells. Exact: the front part, a
    // 0.6 × 1 rectangle, shares an edge with the panel at right angles (C-14), and
    // F = 0.6 F_front→panel.
    const Scene scene = parse_scene_json(R"({"name": "panel", "surfaces": [
      {"name": "floor", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0, 0, 0], "edge1": [1, 0, 0], "edge2": [0, 1, 0]},
      {"name": "panel", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0.4, 0, 0], "edge1": [0, 1, 0], "edge2": [0, 0, 1]}]})",
                                         "panel", ".");
    const double exact = 0.6 * analytic::perpendicular_rectangles(1, 0.6, 1), tolerance = 1e-5;
    const Run r = run_method(scene, Method::hemisphere, 1.0, tolerance);
    INFO("F " << r.S.F(0, 1) << " (error estimate " << r.S.E(0, 1) << "), exact " << exact);
    REQUIRE(std::abs(r.S.F(0, 1) - exact) < tolerance);
}

TEST_CASE("hemisphere: a box resting across a patch hides what is behind it from the points under it", "[formfactor][hemisphere]") {
    // A box rests on the unit floor over x ∈ [0.4, 1] (no bottom face), and a unit panel stands
    // at the floor's edge x = 0, facing +x. From the points under the box the panel is hidden;
    // from those beside it, x < 0.4, nothing hides it: f jumps along the box's foot x = 0.4,
    // inside the floor's one patch. Exact: F = 0.4 F(0.4 × 1 rectangle → panel), the two at
    // right angles along a shared edge (C-14).
    const Scene scene = parse_scene_json(R"({"name": "box", "surfaces": [
      {"name": "floor", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0, 0, 0], "edge1": [1, 0, 0], "edge2": [0, 1, 0]},
      {"name": "panel", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0, 0, 0], "edge1": [0, 1, 0], "edge2": [0, 0, 1]},
      {"name": "box", "material": {"rho": 0.5}, "type": "box", "min": [0.4, 0, 0], "max": [1, 1, 1], "omit": ["-z"]}]})",
                                         "box", ".");
    const double exact = 0.4 * analytic::perpendicular_rectangles(1, 0.4, 1), tolerance = 1e-6;
    const Run r = run_method(scene, Method::hemisphere, 1.0, tolerance);
    INFO("F " << r.S.F(0, 1) << " (error estimate " << r.S.E(0, 1) << "), exact " << exact);
    REQUIRE(std::abs(r.S.F(0, 1) - exact) < 10 * tolerance);
    REQUIRE(std::abs(r.S.F(0, 1) - exact) <= r.S.E(0, 1));
}

TEST_CASE("hemisphere: a patch seen only from a strip of the row's patch that holds no point of the views", "[formfactor][hemisphere]") {
    // A panel hovers over the unit floor in the plane x = 0.02, facing −x, over z ∈ [0.3, 0.6].
    // Only the strip x < 0.02 of the floor sees it; the views' 80 points all have x > 0.026.
    // Exact, by superposition along the shared edge line: F = 0.02 (F_0.6 − F_0.3), F_h the
    // factor from the 0.02 × 1 strip to a 1 × h rectangle at right angles along its edge.
    const Scene scene = parse_scene_json(R"({"name": "strip", "surfaces": [
      {"name": "floor", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0, 0, 0], "edge1": [1, 0, 0], "edge2": [0, 1, 0]},
      {"name": "panel", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0.02, 0, 0.3], "edge1": [0, 0, 0.3], "edge2": [0, 1, 0]}]})",
                                         "strip", ".");
    const double exact = 0.02 * (analytic::perpendicular_rectangles(0.6, 0.02, 1) - analytic::perpendicular_rectangles(0.3, 0.02, 1));
    const double tolerance = 1e-7;
    const Run r = run_method(scene, Method::hemisphere, 1.0, tolerance);
    INFO("F " << r.S.F(0, 1) << " (error estimate " << r.S.E(0, 1) << "), exact " << exact);
    REQUIRE(exact > 1e-4);
    REQUIRE(std::abs(r.S.F(0, 1) - exact) < 10 * tolerance);
}

TEST_CASE("hemisphere: far entries integrated alone keep every entry within its estimate and the rows summing to 1",
          "[formfactor][hemisphere]") {
    // An empty 6 × 3 × 6 room: nothing can block, so the entries at least a patch's size away
    // whose 2 × 2 and 3 × 3 rules agree within 1e-9 are integrated alone (integrate_far), the
    // rest at the views' points. The rows must still sum to 1: the far entries' errors are what
    // they can lose (with the rules agreeing to a hundredth of the tolerance alone, rows of a
    // 10 × 3 × 10 room summed to 1 within 1.9e-7 only). With 1 × 1 patches only 16 entries of
    // the matrix are far: every entry there against the independent `adaptive` at 1e-10. With
    // 0.5 × 0.5 patches most are: every 25th far entry against `adaptive`, and what
    // --debug-pair says of it.
    const Scene scene = parse_scene_json(
        R"({"name": "room", "surfaces": [{"name": "room", "material": {"rho": 0.5, "E": 1}, "type": "box", "min": [0,0,0], "max": [6,3,6], "normals": "inward"}]})",
        "room", ".");
    const double tolerance = 1e-4;
    const formfactor::Options hemisphere{.method = Method::hemisphere, .tolerance = tolerance};
    {
        const Run reference = run_method(scene, Method::adaptive, 1.0, 1e-10);
        const Run r = run_method(scene, Method::hemisphere, 1.0, tolerance);
        REQUIRE(r.F.size() == 144);
        for (std::size_t i = 0; i < r.F.size(); ++i)
            for (std::size_t j = 0; j < r.F.size(); ++j) {
                const double exact = reference.F.value(i, j), F = r.F.value(i, j), E = r.F.std_error(i, j);
                INFO("entry " << i << ", " << j << ": F " << F << " (error estimate " << E << "), adaptive " << exact);
                REQUIRE(std::abs(F - exact) <= E + reference.F.std_error(i, j));
            }
        INFO("1 × 1 patches: max |row sum − 1| = " << max_row_error(r.F));
        REQUIRE(max_row_error(r.F) < 1e-8);
    }
    const Run r = run_method(scene, Method::hemisphere, 0.5, tolerance);
    REQUIRE(r.F.size() == 576);
    INFO("0.5 × 0.5 patches: max |row sum − 1| = " << max_row_error(r.F));
    REQUIRE(max_row_error(r.F) < 1e-8);
    const formfactor::PatchGeometry g(r.mesh);
    const auto quads = r.mesh.index_quads();
    const RayScene rays(r.mesh.vertices, quads);
    const formfactor::Options adaptive{.method = Method::adaptive, .tolerance = 1e-10};
    std::size_t far = 0, checked = 0;
    for (std::uint32_t i = 0; i < r.mesh.radiating_patches; ++i) {
        formfactor::RowDebug debug;
        formfactor::hemisphere_row(r.mesh, g, i, hemisphere, &debug);
        for (std::uint32_t j : debug.far) {
            if (far++ % 25 != 0) continue;
            const double F = r.F.value(i, j), E = r.F.std_error(i, j);
            const formfactor::Estimate exact = formfactor::estimate_pair(r.mesh, i, j, rays, adaptive);
            INFO("far entry " << i << ", " << j << ": F " << F << " (error estimate " << E << "), adaptive " << exact.value);
            REQUIRE(E <= 1e-9);
            REQUIRE(std::abs(F - exact.value) <= E + exact.std_error);
            ++checked;
        }
        if (i == 0) {
            REQUIRE(!debug.far.empty());
            formfactor::RowDebug one;
            one.entry = debug.far.front();
            formfactor::hemisphere_row(r.mesh, g, i, hemisphere, &one);
            INFO(one.how);
            REQUIRE(one.how.starts_with("clear (no blocker in its shaft from patch i) and at least patch i's size away"));
        }
    }
    INFO(far << " far entries, " << checked << " checked");
    REQUIRE(far > 50000);
}

/// The 2 × 2 Gauss rule on an n × n grid of the quad P (of normal nx), Receiver at each point
/// through `occluders`: an independent reference for an entry where f_j kinks or has slits.
double gauss_grid(const formfactor::PatchGeometry &g, std::span<const Point3> P, const Normal3 &nx, formfactor::Receiver &receiver,
                  std::span<const std::uint32_t> occluders, int n) {
    std::vector<quadrature::Node> nodes;
    auto at = [&](double a, double b) { return (1 - a) * (1 - b) * P[0] + a * (1 - b) * P[1] + a * b * P[2] + (1 - a) * b * P[3]; };
    double sum = 0;
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
            const std::array<Point3, 4> q{at(double(a) / n, double(b) / n), at(double(a + 1) / n, double(b) / n),
                                          at(double(a + 1) / n, double(b + 1) / n), at(double(a) / n, double(b + 1) / n)};
            quadrature::patch_rule(q, 2, nodes);
            for (const quadrature::Node &node : nodes) sum += node.w * receiver.visible_factor(node.x, nx, occluders, g) / (n * n);
        }
    return sum;
}

/// Entry (i, j) by gauss_grid on a 64 × 64 grid of patch i, its error taken as its difference
/// from the 32 × 32 grid's.
struct GridReference {
    double value, error;
};
GridReference grid_reference(const PatchMesh &mesh, const formfactor::PatchGeometry &g, std::uint32_t i, std::uint32_t j,
                             std::span<const std::uint32_t> occluders) {
    formfactor::Receiver receiver(g.polygon(j), mesh.patches[j].normal, formfactor::plane_of(mesh.patches[i]));
    const double coarse = gauss_grid(g, g.polygon(i), mesh.patches[i].normal, receiver, occluders, 32);
    const double fine = gauss_grid(g, g.polygon(i), mesh.patches[i].normal, receiver, occluders, 64);
    return {fine, std::abs(fine - coarse)};
}

/// Every patch but i and j that meets the box around both (which holds every segment between
/// them): the occluders for gauss_grid.
std::vector<std::uint32_t> box_occluders(const PatchMesh &mesh, const formfactor::PatchGeometry &g, std::uint32_t i, std::uint32_t j) {
    Point3 lo = g.polygon(i)[0], hi = lo;
    for (const std::uint32_t k : {i, j})
        for (const Point3 &p : g.polygon(k)) lo = glm::min(lo, p), hi = glm::max(hi, p);
    std::vector<std::uint32_t> occluders;
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k) {
        Point3 klo = g.polygon(k)[0], khi = klo;
        for (const Point3 &p : g.polygon(k)) klo = glm::min(klo, p), khi = glm::max(khi, p);
        if (k != i && k != j && glm::all(glm::lessThanEqual(klo, hi)) && glm::all(glm::lessThanEqual(lo, khi))) occluders.push_back(k);
    }
    return occluders;
}

/// Tilted louvre slats in front of a wall (the wall's face toward them, open to the sky): 12 slats
/// 2 m long, 0.15 m deep, 5 mm thick, tilted 30°, 0.12 m apart, 0.2 m from the wall, each a tube
/// of four rectangles (the faces along its length, ends open).
Scene louvres() {
    std::ostringstream s;
    s.precision(17);
    const int n = 12;
    const double depth = 0.15, t = 0.005, tilt = std::numbers::pi / 6, c = std::cos(tilt), sn = std::sin(tilt);
    auto v = [&](const Vector3 &p) {
        std::ostringstream o;
        o.precision(17);
        o << "[" << p.x << "," << p.y << "," << p.z << "]";
        return o.str();
    };
    auto rect = [&](const std::string &name, const Vector3 &corner, const Vector3 &e1, const Vector3 &e2) {
        s << R"(, {"name": ")" << name << R"(", "material": {"rho": 0.5}, "type": "rectangle", "corner": )" << v(corner)
          << R"(, "edge1": )" << v(e1) << R"(, "edge2": )" << v(e2) << "}";
    };
    s << R"({"name": "louvres", "surfaces": [{"name": "wall", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0,0,0], "edge1": [2,0,0], "edge2": [0,0,)"
      << n * 0.12 + 0.2 << "]}";
    for (int k = 0; k < n; ++k) {
        const Vector3 d(0, -depth * c, -depth * sn), thick(0, -t * sn, t * c), along(2, 0, 0);
        const Vector3 o(0, -0.2 + depth * c / 2, 0.1 + k * 0.12 + depth * sn / 2), lo = o - thick / 2.0;
        const std::string name = "slat" + std::to_string(k);
        rect(name + "-top", lo + thick, d, along);
        rect(name + "-bottom", lo, along, d);
        rect(name + "-near", lo, thick, along);
        rect(name + "-far", lo + d, along, thick);
    }
    s << "]}";
    return parse_scene_json(s.str(), "louvres", ".");
}

TEST_CASE("hemisphere: kinks where a slat's edge lines up with the next slat's stay within the estimates", "[formfactor][hemisphere]") {
    // Louvres at 0.2: wall patch 64 sees the slats' undersides past the slats below them, whose
    // edges run parallel to the undersides' edges, so f_j kinks along chords across the wall
    // patch (kink_events). The views' rules at two levels agreed there by chance, 3× closer than
    // the error (0.0956534 ± 3.9e-5 for slat patch 504, against 0.0955349). Every entry of rows
    // 64 and 68 of at least 1e-3 against an independent reference: the 2 × 2 Gauss rule on a
    // 64 × 64 grid of patch i, Receiver at each point with every patch in the two patches' box as an occluder,
    // its error taken as its difference from the 32 × 32 grid's (the kinks make it converge
    // like h²: three times the usual Richardson estimate).
    const PatchMesh mesh = mesh_scene(louvres(), {.max_edge = 0.2});
    const formfactor::PatchGeometry g(mesh);
    const formfactor::Options options{.method = Method::hemisphere, .tolerance = 1e-4};
    int checked = 0, kinked = 0;
    for (const std::uint32_t i : {64u, 68u}) {
        REQUIRE(mesh.surfaces[mesh.patches[i].surface].name == "wall");
        for (const formfactor::RowEntry &e : formfactor::hemisphere_row(mesh, g, i, options)) {
            if (e.F < 1e-3) continue;
            const GridReference grid = grid_reference(mesh, g, i, e.j, box_occluders(mesh, g, i, e.j));
            formfactor::RowDebug debug;
            debug.entry = e.j;
            formfactor::hemisphere_row(mesh, g, i, options, &debug);
            kinked += debug.how.find("kinks") != std::string::npos;
            INFO("entry " << i << ", " << e.j << ": F " << e.F << " ± " << e.E << ", reference " << grid.value << " ± " << grid.error << "\n"
                          << debug.how);
            REQUIRE(e.E <= options.tolerance);
            REQUIRE(std::abs(e.F - grid.value) <= e.E + grid.error);
            ++checked;
        }
    }
    INFO(checked << " entries checked, " << kinked << " with kinks");
    REQUIRE(checked >= 10);
    REQUIRE(kinked >= 5);
}

TEST_CASE("hemisphere: a slat's edge face, 40 times as long as wide, stays within its estimates", "[formfactor][hemisphere]") {
    // Louvres at 0.2: the slats' edge faces are strips 0.2 × 0.005, whose views' pieces are 40
    // squares 5 mm across. Near and sharp are judged at a piece's scale: an entry 0.1 away is far
    // from every piece, and most pieces keep the first level (judged at the strip's length, all
    // 40 took the second, 160 regions). Every entry of at least 1e-4 in the rows of the near and
    // far strips of slat 6 (toward the wall and away from it) against the 64 × 64 Gauss grid, as
    // above.
    const PatchMesh mesh = mesh_scene(louvres(), {.max_edge = 0.2});
    const formfactor::PatchGeometry g(mesh);
    const formfactor::Options options{.method = Method::hemisphere, .tolerance = 1e-4};
    int checked = 0;
    for (const std::string name : {"slat6-near", "slat6-far"}) {
        std::uint32_t i = 0;
        while (mesh.surfaces[mesh.patches[i].surface].name != name) ++i;
        i += 4;  // the strip's middle patch
        REQUIRE(mesh.surfaces[mesh.patches[i].surface].name == name);
        REQUIRE(mesh.patches[i].area < g.diameter[i] * g.diameter[i] / 30);  // a strip
        formfactor::RowDebug debug;
        const std::vector<formfactor::RowEntry> row = formfactor::hemisphere_row(mesh, g, i, options, &debug);
        INFO("row " << i << ": " << debug.regions << " regions at the end of the views");
        REQUIRE(debug.regions < 80);
        for (const formfactor::RowEntry &e : row) {
            if (e.F < 1e-4) continue;
            const GridReference grid = grid_reference(mesh, g, i, e.j, box_occluders(mesh, g, i, e.j));
            INFO("entry " << i << ", " << e.j << ": F " << e.F << " ± " << e.E << ", reference " << grid.value << " ± " << grid.error);
            REQUIRE(e.E <= options.tolerance);
            REQUIRE(std::abs(e.F - grid.value) <= e.E + grid.error);
            ++checked;
        }
    }
    INFO(checked << " entries checked");
    REQUIRE(checked >= 40);
}

TEST_CASE("hemisphere: an entry that no point saw is left out only where the blockers' umbrae hide it", "[formfactor][hemisphere]") {
    // Louvres at 0.2: most of what a slat's face or edge faces lies behind the next slats, and no
    // point of the views' first level sees it. Where the blockers' umbrae from patch i's
    // corners cover it (Receiver::lit_part), it is left out of the row (before, every such entry
    // took the second level over every piece). Each patch facing the row's patch and missing
    // from its row must then be hidden: `adaptive` at 1e-6 gives 0 within its estimate. Rows: a
    // top face of slat 6, a bottom face, and its near and far strips.
    const PatchMesh mesh = mesh_scene(louvres(), {.max_edge = 0.2});
    const formfactor::PatchGeometry g(mesh);
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    const formfactor::Options options{.method = Method::hemisphere, .tolerance = 1e-4};
    int missing = 0;
    for (const std::string name : {"slat6-top", "slat6-bottom", "slat6-near", "slat6-far"}) {
        std::uint32_t i = 0;
        while (mesh.surfaces[mesh.patches[i].surface].name != name) ++i;
        i += 4;
        REQUIRE(mesh.surfaces[mesh.patches[i].surface].name == name);
        const std::vector<formfactor::RowEntry> row = formfactor::hemisphere_row(mesh, g, i, options);
        for (std::uint32_t j = 0; j < mesh.radiating_patches; ++j) {
            if (j == i || !formfactor::faces_each_other(mesh, g, i, j)) continue;
            if (std::any_of(row.begin(), row.end(), [&](const formfactor::RowEntry &e) { return e.j == j; })) continue;
            ++missing;
            const formfactor::Estimate exact = formfactor::estimate_pair(mesh, i, j, rays, {.method = Method::adaptive, .tolerance = 1e-6});
            INFO("row " << i << " (" << name << "), entry " << j << " missing; adaptive " << exact.value << " ± " << exact.std_error);
            REQUIRE(exact.value <= exact.std_error + 1e-15);
        }
    }
    INFO(missing << " entries left out");
    REQUIRE(missing > 100);
}

TEST_CASE("hemisphere and adaptive: light between every point of a cell counts in the estimates", "[formfactor][hemisphere][adaptive]") {
    // Louvres at 0.2: the underside of slat 6 (patch 340) sees wall patches 10 and 12 partly
    // through the slits between the slats below. In 9 of the 64 regions that adaptive starts
    // from, and in some of the cells that hemisphere refines entry 10 in, no node sees the wall,
    // though part of each cell does: the rules agreed on 0 there, and both methods came out
    // 0.0018824 (estimates below 1e-6) against 0.0019248 (a ray cast: 0.0019230 ± 4.4e-6). Those cells now count
    // the factor to what the slats' umbrae leave of the wall as their error. The reference is the
    // 2 × 2 Gauss rule on a 64 × 64 grid of patch 340, Receiver at each point with every patch as
    // an occluder, its error taken as its difference from the 32 × 32 grid's.
    const PatchMesh mesh = mesh_scene(louvres(), {.max_edge = 0.2});
    const formfactor::PatchGeometry g(mesh);
    const std::uint32_t i = 340;
    REQUIRE(mesh.surfaces[mesh.patches[i].surface].name == "slat6-bottom");
    const formfactor::Options options{.method = Method::hemisphere, .tolerance = 1e-6};
    const std::vector<formfactor::RowEntry> row = formfactor::hemisphere_row(mesh, g, i, options);
    for (const std::uint32_t j : {10u, 12u}) {
        REQUIRE(mesh.surfaces[mesh.patches[j].surface].name == "wall");
        std::vector<std::uint32_t> occluders;
        for (std::uint32_t k = 0; k < mesh.patches.size(); ++k)
            if (k != i && k != j) occluders.push_back(k);
        const GridReference grid = grid_reference(mesh, g, i, j, occluders);
        const double reference_error = grid.error;
        const auto e = std::find_if(row.begin(), row.end(), [&](const formfactor::RowEntry &r) { return r.j == j; });
        REQUIRE(e != row.end());
        const formfactor::SymmetricEstimate a =
            formfactor::adaptive_pair(mesh, g, i, j, formfactor::Options{.method = Method::adaptive, .tolerance = 1e-6}, nullptr);
        INFO("entry " << i << ", " << j << ": hemisphere " << e->F << " ± " << e->E << ", adaptive " << a.ij.value << " ± " << a.ij.std_error
                      << ", reference " << grid.value << " ± " << reference_error);
        REQUIRE(reference_error < 1e-3 * grid.value);
        REQUIRE(std::abs(e->F - grid.value) <= e->E + reference_error);
        REQUIRE(std::abs(a.ij.value - grid.value) <= a.ij.std_error + reference_error);
    }
}

TEST_CASE("hemisphere: an occluder edge nearly parallel to the receiver's kinks the entry over a narrow band", "[formfactor][hemisphere]") {
    // The Cornell box at --max-edge 100: from the back wall's bottom row, a vertical edge of the
    // tall block casts its shadow across a triangle of the red wall whose edge runs 1.2° off
    // vertical. Across a band a few millimetres wide on the back-wall patch, the shadow sweeps over
    // that edge and f_j's slope changes by its whole jump: at the views' scale a kink, which no
    // plane of exactly parallel edges marked. The views' rules agreed at two levels and the entry
    // came out 0.00092335 ± 6.4e-7 against adaptive's 0.00090797 at 1e-8. The pair counts as a
    // kink now (kink_events, nearly parallel), its slope jump measured across the band.
    const PatchMesh mesh = mesh_scene(load_scene("cornell"), {.max_edge = 100});
    const formfactor::PatchGeometry g(mesh);
    auto patch_near = [&](const std::string &surface, const Point3 &p) {  // the surface's patch whose centroid is nearest p
        std::uint32_t best = 0;
        double distance = 1e300;
        for (std::uint32_t k = 0; k < mesh.patches.size(); ++k)
            if (mesh.surfaces[mesh.patches[k].surface].name == surface && glm::length(mesh.patches[k].centroid - p) < distance)
                best = k, distance = glm::length(mesh.patches[k].centroid - p);
        return best;
    };
    const std::uint32_t i = patch_near("back_wall", Point3(412.6, 45.7, 559.2)), j = patch_near("left_wall", Point3(553.4, 160.2, 226.7));
    REQUIRE(glm::length(mesh.patches[j].centroid - Point3(553.4, 160.2, 226.7)) < 1);
    const std::vector<formfactor::RowEntry> row = formfactor::hemisphere_row(mesh, g, i, formfactor::Options{.method = Method::hemisphere, .tolerance = 1e-6});
    const auto e = std::find_if(row.begin(), row.end(), [&](const formfactor::RowEntry &r) { return r.j == j; });
    REQUIRE(e != row.end());
    const formfactor::SymmetricEstimate a =
        formfactor::adaptive_pair(mesh, g, i, j, formfactor::Options{.method = Method::adaptive, .tolerance = 1e-8}, nullptr);
    INFO("entry " << i << ", " << j << ": hemisphere " << e->F << " ± " << e->E << ", adaptive " << a.ij.value << " ± " << a.ij.std_error);
    REQUIRE(a.ij.std_error < 1e-3 * e->E);
    REQUIRE(std::abs(e->F - a.ij.value) <= e->E + a.ij.std_error);
}

TEST_CASE("hemisphere: a patch whose plane cuts the row's patch away from it", "[formfactor][hemisphere]") {
    // A cabinet face's patch hovers 0.3 above a floor patch of the office scene (room 10 × 3 × 10
    // at --max-edge 0.35), in a plane that cuts the floor patch 0.55 into its width. Behind the
    // plane f = 0; in front it falls to 0 at the plane like the distance: a kink 0.1 into the
    // views' right-hand cells, where all their points lie in front. Their rules integrated the
    // front's continuation over the whole cell and agreed: 1.5e-4 short, estimate 2.4e-5 at 1e-4.
    // The cells the plane cuts now count their bound (0 to the unoccluded factor over their part
    // in front), and the entry is integrated afresh over the front part where that exceeds the
    // tolerance: at 0.3 (F = 0.0106) always; 1 and 2 above the floor (F = 7.2e-4 and 1.1e-4),
    // the bound holds at 1e-2 and 1e-3. Against the independent `adaptive` at 1e-10.
    for (const char *height : {"0.3", "1", "2"}) {
        const Scene scene = parse_scene_json(std::string(R"({"name": "kink", "surfaces": [
          {"name": "floor", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0, 0, 0], "edge1": [0.3448275862068966, 0, 0], "edge2": [0, 0.3448275862068966, 0]},
          {"name": "panel", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0.18965517241379, 0.0804597701149425, )") +
                                                 height + R"(], "edge1": [0, 0.3333333333333333, 0], "edge2": [0, 0, 0.3]}]})",
                                             "kink", ".");
        const double reference = run_method(scene, Method::adaptive, 1.0, 1e-10).S.F(0, 1);
        for (double tolerance : {1e-2, 1e-3, 1e-4, 1e-5}) {
            const Run r = run_method(scene, Method::hemisphere, 1.0, tolerance);
            INFO("panel " << height << " above the floor, tolerance " << tolerance << ": F " << r.S.F(0, 1) << " (error estimate "
                          << r.S.E(0, 1) << "), adaptive " << reference);
            REQUIRE(std::abs(r.S.F(0, 1) - reference) < tolerance);
            REQUIRE(std::abs(r.S.F(0, 1) - reference) <= r.S.E(0, 1));
            REQUIRE(r.S.E(0, 1) <= tolerance);
        }
    }
}

TEST_CASE("hemisphere: a floor patch of the office scene under a cabinet's edge", "[formfactor][hemisphere]") {
    // The office scene's floor patch at x ∈ [9.31, 9.66], z ∈ [6.90, 7.24], and the cabinet
    // [8, 9.5] × [0, 1.5] × [6, 8] that stands across it, meshed as there. The cabinet's face
    // x = 9.5 cuts the patch; its patches over z ∈ [6.67, 7] and [7, 7.33] stand on the patch
    // along that chord, each along part of it: f is singular where the contact ends, at z = 7,
    // inside the chord. Not cut there, the two were 1.4e-4 off (estimates 8e-5) with the
    // patch's corners in the second order below; the patches above them were up to 1.5e-4 off
    // (estimate 2.3e-5) in the first order, from the kink along the chord (the test above).
    // Every entry of the floor's row against the independent `adaptive` at 1e-10.
    for (const char *floor : {R"("corner": [9.310344827586206, 0, 6.896551724137931], "edge1": [0, 0, 0.3448275862068966], "edge2": [0.3448275862068966, 0, 0])",
                              R"("corner": [9.310344827586206, 0, 7.241379310344827], "edge1": [0.3448275862068966, 0, 0], "edge2": [0, 0, -0.3448275862068966])"}) {
        const Scene scene = parse_scene_json(std::string(R"({"name": "cabinet", "surfaces": [
      {"name": "floor", "material": {"rho": 0.5}, "type": "rectangle", )") + floor + R"(},
      {"name": "cabinet", "material": {"rho": 0.5, "E": 1}, "type": "box", "min": [8, 0, 6], "max": [9.5, 1.5, 8]}]})",
                                             "cabinet", ".");
        const Run reference = run_method(scene, Method::adaptive, 0.35, 1e-10);
        const double tolerance = 1e-4;
        const Run r = run_method(scene, Method::hemisphere, 0.35, tolerance);
        REQUIRE(r.mesh.surfaces[0].patch_count == 1);
        int seen = 0;
        for (std::size_t j = 1; j < r.F.size(); ++j) {
            const double exact = reference.F.value(0, j), F = r.F.value(0, j), E = r.F.std_error(0, j);
            INFO(floor << ": entry " << j << ": F " << F << " (error estimate " << E << "), adaptive " << exact);
            REQUIRE(std::abs(F - exact) < tolerance);
            REQUIRE(std::abs(F - exact) <= E);
            seen += exact > 1e-3;
        }
        REQUIRE(seen >= 10);  // the patches of the cabinet's face x = 9.5 nearest the floor patch
    }
}

TEST_CASE("hemisphere: the views' second level takes the entries near patch i and those with sharp shadows",
          "[formfactor][hemisphere]") {
    // The office scene (a 10 × 3 × 10 room, two desks, two cabinets and a partition at
    // --max-edge 0.35). Four rows, each with entries whose first level (20 points per piece of
    // patch i) is wrong by more than its estimate, against the independent `adaptive` at 1e-9:
    //  - floor patch 868, x ∈ [9.31, 9.66], z ∈ [5.86, 6.21], has the cabinet [8, 9.5] × [0, 1.5]
    //    × [6, 8] standing across its corner: the row's pieces are cut along the faces x = 9.5 and
    //    z = 6. Entries 343, 344 and 352 (the wall x = 10 beside the cabinet, 0.5 ≤ y ≤ 0.83) are
    //    partly hidden by the cabinet's corner, whose shadow is sharp: at the first level 3.7e-5
    //    off, estimate 4.2e-6.
    //  - floor patch 785 at (0.86, 0, 6.72), 0.1 from the cabinet [1, 2] × [0, 2] × [7, 9], sees
    //    ceiling patch 2142 past it (sharp shadows): at the first level 6.0e-5 off, estimate 6.7e-6.
    //  - cabinet face patch 3124 (z = 8, x ∈ [8.3, 8.6], y ∈ [0, 0.3]) and floor patch 690, whose
    //    corner is 0.02 from it (near: f_j is near-singular): at the first level 7.6e-5 off,
    //    estimate 3.3e-5.
    //  - floor patch 1255, x ∈ [2.76, 3.10], z ∈ [1.03, 1.38], mostly under desk 1 (0.7 high, to
    //    x = 3), sees ceiling patch 1975 above the desk only through a strip along the desk's
    //    edge, between every point of the first level: no point saw it, and it came out 0 with
    //    estimate 0 (adaptive: 3.1e-5). It takes the second level whatever its estimate.
    const Scene scene = parse_scene_json(R"({"name": "office", "materials": {"m": {"rho": 0.5, "E": 1}}, "surfaces": [
      {"name": "room", "material": "m", "type": "box", "min": [0, 0, 0], "max": [10, 3, 10], "normals": "inward"},
      {"name": "desk1", "material": "m", "type": "box", "min": [1, 0.7, 1], "max": [3, 0.75, 2]},
      {"name": "desk2", "material": "m", "type": "box", "min": [6, 0.7, 1], "max": [8, 0.75, 2]},
      {"name": "cab1", "material": "m", "type": "box", "min": [1, 0, 7], "max": [2, 2, 9]},
      {"name": "cab2", "material": "m", "type": "box", "min": [8, 0, 6], "max": [9.5, 1.5, 8]},
      {"name": "partition", "material": "m", "type": "box", "min": [4.5, 0, 3], "max": [4.6, 1.8, 7]}]})",
                                         "office", ".");
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 0.35});
    REQUIRE(mesh.patches.size() == 3328);
    REQUIRE(glm::length(mesh.patches[868].centroid - Point3(9.4827586, 0, 6.0344828)) < 1e-6);
    REQUIRE(glm::length(mesh.patches[785].centroid - Point3(0.86206897, 0, 6.7241379)) < 1e-6);
    REQUIRE(glm::length(mesh.patches[3124].centroid - Point3(8.45, 0.15, 8)) < 1e-6);
    REQUIRE(glm::length(mesh.patches[1255].centroid - Point3(2.9310345, 0, 1.2068966)) < 1e-6);
    REQUIRE(glm::length(mesh.patches[1975].centroid - Point3(2.5862069, 3, 1.2068966)) < 1e-6);
    const formfactor::PatchGeometry g(mesh);
    const double tolerance = 1e-4;
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    struct Case {
        std::uint32_t i;
        std::vector<std::uint32_t> entries;
        double least;  // what adaptive gives them at least: no entry is 0
    };
    const std::vector<Case> cases = {{868, {343, 344, 352}, 1e-3}, {785, {2142}, 1e-3}, {3124, {690}, 1e-3}, {1255, {1975}, 2e-5}};
    for (const auto &[i, entries, least] : cases) {
        const std::vector<formfactor::RowEntry> row = formfactor::hemisphere_row(mesh, g, i, {.method = Method::hemisphere, .tolerance = tolerance});
        for (std::uint32_t j : entries) {
            const auto entry = std::find_if(row.begin(), row.end(), [&](const formfactor::RowEntry &e) { return e.j == j; });
            REQUIRE(entry != row.end());
            const formfactor::Estimate exact = formfactor::estimate_pair(mesh, i, j, rays, {.method = Method::adaptive, .tolerance = 1e-9});
            INFO("entry " << i << ", " << j << ": F " << entry->F << " (error estimate " << entry->E << "), adaptive " << exact.value);
            REQUIRE(exact.value > least);
            REQUIRE(std::abs(entry->F - exact.value) <= entry->E + exact.std_error);
        }
    }
}

TEST_CASE("hemisphere: where the views hold everything, the second level takes only the entries that need it", "[formfactor][hemisphere]") {
    // An open block of four buildings (bottomless boxes, capped by the ground) on a 30 × 30
    // ground, at --max-edge 2. From a ground patch or a wall patch, what the row faces is
    // mostly buildings' faces, which can block: the views hold everything. The second level runs
    // in the first level's trees but gives only the entries over the tolerance, near, with sharp
    // shadows, or that no point of the first level saw; the others keep the first level's 20
    // points per piece (before, every entry took the second level). Those must stay within
    // their estimates: every one of them in four rows, against `adaptive` at 1e-9. (Some entries
    // of the second level are not: a's wall patch at (6, 3, 5) to the ground patch at (22, −6),
    // past b's corner, 3.889e-5 ± 4.2e-7 against 3.835e-5, the same bits before this change:
    // shadows' events between the points, docs/design-notes.md.)
    const Scene scene = parse_scene_json(R"({"name": "block", "materials": {"m": {"rho": 0.5, "E": 1}}, "surfaces": [
      {"name": "ground", "material": "m", "type": "rectangle", "corner": [-7, -7, 0], "edge1": [30, 0, 0], "edge2": [0, 30, 0]},
      {"name": "a", "material": "m", "type": "box", "min": [0, 0, 0], "max": [6, 6, 12], "omit": ["-z"]},
      {"name": "b", "material": "m", "type": "box", "min": [10, 0, 0], "max": [16, 6, 6], "omit": ["-z"]},
      {"name": "c", "material": "m", "type": "box", "min": [0, 10, 0], "max": [6, 16, 9], "omit": ["-z"]},
      {"name": "d", "material": "m", "type": "box", "min": [10, 10, 0], "max": [16, 16, 15], "omit": ["-z"]}]})",
                                         "block", ".");
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 2});
    const formfactor::PatchGeometry g(mesh);
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    auto patch_at = [&](const Point3 &c) {
        std::uint32_t best = 0;
        for (std::uint32_t k = 1; k < mesh.patches.size(); ++k)
            if (glm::length(mesh.patches[k].centroid - c) < glm::length(mesh.patches[best].centroid - c)) best = k;
        return best;
    };
    const formfactor::Options options{.method = Method::hemisphere, .tolerance = 1e-4};
    int first_only = 0, second = 0, entries = 0;
    for (const Point3 &c : {Point3(8, 8, 0), Point3(7, 3, 0), Point3(6, 3, 5), Point3(10, 13, 7)}) {
        const std::uint32_t i = patch_at(c);
        INFO("row " << i << " of " << mesh.surfaces[mesh.patches[i].surface].name);
        formfactor::RowDebug debug;
        for (const formfactor::RowEntry &e : formfactor::hemisphere_row(mesh, g, i, options, &debug)) {
            ++entries;
            REQUIRE(e.E <= options.tolerance);
            if (std::binary_search(debug.second.begin(), debug.second.end(), e.j)) {
                ++second;
                continue;
            }
            if (std::binary_search(debug.far.begin(), debug.far.end(), e.j)) continue;  // integrated alone, not in the views
            ++first_only;
            const formfactor::Estimate exact = formfactor::estimate_pair(mesh, i, e.j, rays, {.method = Method::adaptive, .tolerance = 1e-9});
            INFO("entry " << i << ", " << e.j << ": F " << e.F << " ± " << e.E << ", adaptive " << exact.value);
            REQUIRE(std::abs(e.F - exact.value) <= e.E + exact.std_error + 1e-15);  // (rounding: a hidden entry's leaves cancel to ~1e-17)
        }
    }
    INFO(entries << " entries: " << first_only << " from the first level alone, " << second << " from the second");
    REQUIRE(first_only > entries / 2);
    REQUIRE(second > 20);
}

TEST_CASE("hemisphere: a patch touching part of an edge, as on meshes that do not conform", "[formfactor][hemisphere]") {
    // A 0.3 × 1/3 wall patch stands on the edge of a floor patch offset along it, as a partition's
    // patch on a floor meshed apart: the floor touches the wall's foot over z ∈ [0.195, 1/3]
    // only, and reaches under it. f is singular at the contact's end z = 0.195, inside the
    // wall's edge, where the views' cells put it between their points: at 1e-4 their estimate
    // (7.6e-5) was 6× short of the error (4.7e-4). Cut there, the wall leaves a slender strip
    // beyond the contact's end (the second case: 0.046 × 1/3 beyond z = 0.287), whose rules
    // missed the corner's structure (3.4e-4 off, estimate 8.6e-5) until it was cut across. Cut
    // across, the cell on the contact (the third case: 0.09 × 0.08) had rules 7.3e-5 apart and
    // was 2.8e-4 off, until cells on a contact were split to an eighth of the patch. Against the
    // independent `adaptive` at 1e-10.
    for (const char *floor : {R"("corner": [-0.11724137931034484, 0, 0.19540229885057])", R"("corner": [-0.27586206896551724, 0, -0.05747126436781609])",
                              R"("corner": [-0.27586206896551724, 0, 0.2413793103448276])"}) {
        const Scene scene = parse_scene_json(std::string(R"({"name": "contact", "surfaces": [
      {"name": "wall", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0, 0, 0], "edge1": [0, 0.3, 0], "edge2": [0, 0, 0.3333333333333333]},
      {"name": "floor", "material": {"rho": 0.5}, "type": "rectangle", )") + floor + R"(, "edge1": [0, 0, 0.3448275862068966], "edge2": [0.3448275862068966, 0, 0]}]})",
                                             "contact", ".");
        const double reference = run_method(scene, Method::adaptive, 2.0, 1e-10).S.F(0, 1);
        for (double tolerance : {1e-4, 1e-5}) {
            const Run r = run_method(scene, Method::hemisphere, 2.0, tolerance);
            INFO(floor << ", tolerance " << tolerance << ": F " << r.S.F(0, 1) << " (error estimate " << r.S.E(0, 1) << "), adaptive "
                       << reference);
            REQUIRE(std::abs(r.S.F(0, 1) - reference) < tolerance);
            REQUIRE(std::abs(r.S.F(0, 1) - reference) <= r.S.E(0, 1));
        }
    }
}

TEST_CASE("hemisphere: what can block is told apart from the scene's hull", "[formfactor][hemisphere]") {
    // A patch whose plane has the whole scene on one side hides nothing: the room's walls, the
    // two squares. The floating cubes' faces and the obstruction between the squares can.
    const PatchMesh room = mesh_scene(room_with_cubes(), {.max_edge = 1.5});
    const formfactor::PatchGeometry g(room);
    for (std::uint32_t k = 0; k < room.patches.size(); ++k) {
        INFO("patch " << k << " of " << room.surfaces[room.patches[k].surface].name);
        REQUIRE(g.blocks[k] == (room.patches[k].surface != 0));
    }
    const PatchMesh squares = mesh_scene(squares_with(0.2, 0.7, 0.1, 0.9, 0.5), {.max_edge = 0.5});
    const formfactor::PatchGeometry h(squares);
    for (std::uint32_t k = 0; k < squares.patches.size(); ++k) REQUIRE(h.blocks[k] == (squares.patches[k].surface == 2));
}

TEST_CASE("hemisphere: enclosed scenes are told from open ones, where the row sum is not redistributed", "[formfactor][hemisphere]") {
    // Enclosed: every patch radiates and the ones that cannot block are one convex shell with
    // normals in, so every ray from the scene meets a patch. Open: a sky, or a shell with its
    // normals out, or no closed shell at all.
    auto enclosed = [](const Scene &scene, double h) {
        const PatchMesh mesh = mesh_scene(scene, {.max_edge = h});
        return formfactor::PatchGeometry(mesh).enclosed;
    };
    REQUIRE(enclosed(load_scene("furnace_box"), 0.34));
    REQUIRE(enclosed(load_scene("sphere_interior"), 1.0));
    REQUIRE(enclosed(room_with_cubes(), 1.5));
    REQUIRE(enclosed(room_with_turned_solids(), 0.4));  // solids resting on the floor, their feet facing it
    REQUIRE_FALSE(enclosed(load_scene("parallel_squares"), 0.5));
    REQUIRE_FALSE(enclosed(load_scene("obstructed_squares"), 0.5));
    REQUIRE_FALSE(enclosed(squares_with(0.2, 0.7, 0.1, 0.9, 0.5), 0.5));
    // The Cornell box is open at the front (the camera's side).
    REQUIRE_FALSE(enclosed(load_scene("cornell"), 100));
    // In an open scene each row's sum (1 − the patch's sky view factor) matches `adaptive`'s
    // within the two rows' summed estimates: two squares facing each other across a gap, a
    // block between them.
    const Scene scene = squares_with(0.2, 0.7, 0.1, 0.9, 0.5);
    const Run h = run_method(scene, Method::hemisphere, 0.25, 1e-5);
    const Run a = run_method(scene, Method::adaptive, 0.25, 1e-8);
    for (std::size_t i = 0; i < h.F.size(); ++i) {
        double sh = 0, eh = 0, sa = 0, ea = 0;
        h.F.for_each_in_row(i, [&](std::size_t, double f, double e) { sh += f, eh += e; });
        a.F.for_each_in_row(i, [&](std::size_t, double f, double e) { sa += f, ea += e; });
        INFO("row " << i << ": hemisphere " << sh << " ± " << eh << ", adaptive " << sa << " ± " << ea);
        REQUIRE(std::abs(sh - sa) <= eh + ea);
    }
}

namespace {

/// From a few points on every `stride`-th patch, 64 cosine-distributed directions each: the patch
/// the tree says each direction meets must be the one a double-precision ray hits first, but for
/// rays that graze an edge. Returns the directions that agree.
int check_against_rays(const Scene &scene, double max_edge, std::uint32_t stride) {
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = max_edge});
    const formfactor::PatchGeometry g(mesh);
    const auto quads = mesh.index_quads();
    const BruteForceVisibility rays(mesh.vertices, quads);  // double precision, as the tree
    Rng rng(5, 0);
    std::vector<std::pair<std::uint32_t, double>> seen;
    int checked = 0, near_edges = 0;
    for (std::uint32_t i = 0; i < mesh.radiating_patches; i += stride) {
        formfactor::hemisphere::View view(mesh, g, i);
        const Frame frame = Frame::from_normal(mesh.patches[i].normal);
        for (int p = 0; p < 4; ++p) {
            const Point3 x = g.sample(i, {0.05 + 0.9 * rng.uniform(), 0.05 + 0.9 * rng.uniform()});
            view.view(x, seen);
            view.tree().check();  // the visibility tree's invariants (hemisphere/bsp.h) after every view
            std::vector<Ray> batch;
            for (int d = 0; d < 64; ++d)
                batch.push_back({x,
                                 frame.to_world(warp::square_to_cosine_hemisphere({rng.uniform(), rng.uniform()})), i});
            std::vector<Hit> hits(batch.size());
            rays.closest_hits(batch, hits);
            for (std::size_t d = 0; d < batch.size(); ++d) {
                const int expected = hits[d].patch == kNoPatch ? -1 : static_cast<int>(hits[d].patch);
                const int got = view.seen(batch[d].direction);
                if (got == expected) {
                    ++checked;
                    continue;
                }
                // Disagreement is allowed only for a ray that grazes an edge, where the two
                // patches' projections meet (within rounding of the two computations).
                const Point3 y = batch[d].origin + hits[d].t * batch[d].direction;
                double edge = 1e300;
                for (int q : {expected, got}) {
                    if (q < 0) continue;
                    const auto c = g.polygon(static_cast<std::uint32_t>(q));
                    for (std::size_t k = 0; k < c.size(); ++k) {
                        const Vector3 e = c[(k + 1) % c.size()] - c[k];
                        const double s = std::clamp(glm::dot(y - c[k], e) / glm::dot(e, e), 0.0, 1.0);
                        edge = std::min(edge, glm::length(y - (c[k] + s * e)));
                    }
                }
                INFO(scene.name << ", patch " << i << ": direction " << d << " hits " << expected << ", the tree says " << got
                                << ", " << edge << " from an edge");
                REQUIRE(edge < 1e-6);
                ++near_edges;
            }
        }
    }
    INFO(checked << " directions agree, " << near_edges << " graze an edge");
    REQUIRE(near_edges <= checked / 1000);
    return checked;
}

/// A closed 4 × 3 × 4 room with a unit cube resting on its floor (its bottom face on the floor,
/// facing it) and a cube floating above it, every face its own surface.
Scene room_with_resting_cube() {
    std::ostringstream s;
    s << R"({"name": "resting", "surfaces": [{"name": "room", "material": {"rho": 0.5, "E": 1}, "type": "box", "min": [0,0,0], "max": [4,3,4], "normals": "inward"})";
    const char *faces[6] = {"-x", "+x", "-y", "+y", "-z", "+z"};
    for (int c = 0; c < 2; ++c)
        for (int f = 0; f < 6; ++f) {
            const double x = 1.5 + 0.6 * c, y = 2.0 * c, z = 1.5 - 0.4 * c;
            s << R"(, {"name": "c)" << c << faces[f] << R"(", "material": {"rho": 0.5}, "type": "box", "min": [)" << x << "," << y << ","
              << z << "], \"max\": [" << x + 1 << "," << y + 1 << "," << z + 1 << "], \"omit\": [";
            for (int g = 0, first = 1; g < 6; ++g)
                if (g != f) s << (first ? "" : ",") << "\"" << faces[g] << "\"", first = 0;
            s << "]}";
        }
    s << "]}";
    return parse_scene_json(s.str(), "resting", ".");
}


}  // namespace

TEST_CASE("hemisphere: convex solids of any orientation go in the trees as their outlines", "[formfactor][hemisphere]") {
    // Each solid is found with its corners (8, 6, 4, 8), also where a face cannot block (the
    // prism's and the resting box's feet on the floor); from outside, the trees see in every
    // direction what a ray hits first, and every row of the closed room sums to 1 but the feet's
    // (they face the floor they stand on, and see nothing).
    const Scene scene = room_with_turned_solids();
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 0.4});
    const formfactor::PatchGeometry g(mesh);
    std::vector<std::size_t> corners;
    for (std::size_t shell = 0; shell < g.solid_corners.size(); ++shell)
        if (!g.solid_corners[shell].empty()) corners.push_back(g.solid_corners[shell].size());
    std::sort(corners.begin(), corners.end());
    REQUIRE(corners == std::vector<std::size_t>{4, 6, 8, 8});
    REQUIRE(check_against_rays(scene, 0.4, 3) > 3000);
    // A floor patch partly under a foot sees nothing from there (its points are on the solid's
    // surface, under it): its row sums to the share of it that no foot covers.
    const Run r = run_method(scene, Method::hemisphere, 0.4, 1e-3);
    std::vector<std::uint32_t> feet;
    for (std::uint32_t k = 0; k < r.mesh.patches.size(); ++k)
        if (r.mesh.patches[k].normal.y < -0.999 && r.mesh.patches[k].centroid.y < 1e-9) feet.push_back(k);
    REQUIRE(feet.size() > 2);
    const formfactor::PatchGeometry rg(r.mesh);
    int covered = 0;
    for (std::uint32_t i = 0; i < r.F.size(); ++i) {
        double expected = 1;
        for (std::uint32_t f : feet) {
            if (i == f || r.mesh.patches[i].normal.y < 0.999 || r.mesh.patches[i].centroid.y > 1e-9) continue;
            formfactor::Polygon3 part, next;  // floor patch i within foot patch f (convex): clipped by f's edges' vertical planes
            const auto c = rg.polygon(i), q = rg.polygon(f);
            part.n = static_cast<int>(c.size());
            std::copy(c.begin(), c.end(), part.v.begin());
            for (std::size_t e = 0; e < q.size() && part.n >= 3; ++e) {
                const Vector3 inward = glm::cross(r.mesh.patches[f].normal, q[(e + 1) % q.size()] - q[e]);
                formfactor::clip(part.span(), {inward, glm::dot(inward, q[e])}, 0.0, next);
                part = next;
            }
            if (part.n >= 3) expected -= glm::length(vector_area(part.span())) / r.mesh.patches[i].area;
        }
        covered += expected < 1 - 1e-12;
        double sum = 0;
        r.F.for_each_in_row(i, [&](std::size_t, double f, double) { sum += f; });
        const bool foot = std::find(feet.begin(), feet.end(), i) != feet.end();
        if (foot) expected = 0;
        INFO("row " << i << " of " << r.mesh.surfaces[r.mesh.patches[i].surface].name << ": sum " << sum << ", expected " << expected);
        // Within 1e-6, as the room with cubes' rows (far entries sum within 1e-9 each; the worst
        // row here is 1.1e-7 off, as it was before solids went in as outlines).
        REQUIRE(std::abs(sum - expected) < 1e-6);
    }
    INFO(covered << " floor patches partly under a foot");
    REQUIRE(covered > 0);
}

TEST_CASE("hemisphere: a tile's shaft, widened, holds what its patches' shafts hold", "[formfactor][hemisphere]") {
    // Rows search the blockers in each entry's shaft among those in the shaft to its tile (the
    // bounding rectangle of a block of a wall's patches), widened by twice its tolerance, where
    // that holds any. Every tile must hold its patches, and on every 7th row of the room with
    // turned solids, each entry's blockers (by the BVH, as before tiles) must be among its tile's.
    const PatchMesh mesh = mesh_scene(room_with_turned_solids(), {.max_edge = 0.4});
    const formfactor::PatchGeometry g(mesh);
    REQUIRE(g.tile_patches.size() > 20);
    for (std::size_t t = 0; t < g.tile_patches.size(); ++t) {
        const std::vector<Point3> &tile = g.tile_polygon[t];
        const Normal3 &n = mesh.patches[g.tile_patches[t][0]].normal;
        REQUIRE(glm::dot(vector_area(tile), n) > 0);
        for (std::uint32_t k : g.tile_patches[t]) {
            REQUIRE(g.tile[k] == static_cast<int>(t));
            for (const Point3 &p : g.polygon(k))
                for (std::size_t e = 0; e < tile.size(); ++e) REQUIRE(glm::dot(glm::cross(n, tile[(e + 1) % tile.size()] - tile[e]), p - tile[e]) >= 0);
        }
    }
    int shafts = 0, held = 0;
    for (std::uint32_t i = 0; i < mesh.radiating_patches; i += 7) {
        const formfactor::Plane plane_i{mesh.patches[i].normal, glm::dot(mesh.patches[i].normal, mesh.patches[i].centroid)};
        for (std::uint32_t j = 0; j < mesh.radiating_patches; ++j) {
            if (j == i || g.tile[j] < 0) continue;
            const formfactor::Plane plane_j{mesh.patches[j].normal, glm::dot(mesh.patches[j].normal, mesh.patches[j].centroid)};
            formfactor::Polygon3 front;
            formfactor::clip(g.polygon(i), plane_j, 0.0, front);
            const formfactor::Receiver receiver(g.polygon(j), mesh.patches[j].normal, plane_i);
            const formfactor::Receiver whole(g.tile_polygon[static_cast<std::size_t>(g.tile[j])], mesh.patches[j].normal, plane_i);
            formfactor::Shaft shaft, tile;
            if (front.n < 3 || receiver.empty() || !shaft.build(front.span(), receiver.polygon())) continue;
            REQUIRE(!whole.empty());
            REQUIRE(tile.build(front.span(), whole.polygon()));
            std::vector<std::uint32_t> inside, near;
            g.bvh.collect(shaft, i, j, inside);
            g.bvh.collect(tile.widened(2 * tile.tolerance()), i, i, near);
            ++shafts, held += !inside.empty();
            for (std::uint32_t k : inside) {
                INFO("row " << i << ", entry " << j << ": blocker " << k << " in its shaft, not in its tile's");
                REQUIRE(std::binary_search(near.begin(), near.end(), k));
            }
        }
    }
    INFO(shafts << " shafts, " << held << " holding blockers");
    REQUIRE(held > 100);
}

TEST_CASE("hemisphere: the tree sees in every direction the patch a ray hits first", "[formfactor][hemisphere]") {
    // Floating cubes (the back faces of each are left out from outside it), and a cube resting on
    // the floor: from the floor under it, a point is inside that cube and sees only its back faces.
    REQUIRE(check_against_rays(room_with_cubes(), 1.0, 7) > 3000);
    REQUIRE(check_against_rays(room_with_resting_cube(), 0.5, 3) > 3000);
}

TEST_CASE("hemisphere: a view's factors equal Receiver's, the integrand of the entries refined alone", "[formfactor][hemisphere]") {
    // The second phase integrates single entries with Receiver (the occluders in the shaft,
    // clipped and subtracted) where the first used views: the two must be one integrand. From
    // random points on every 5th patch of the room with cubes (floating, and resting on the
    // floor), every entry's factor by each, Receiver's occluders being the patches in the shaft
    // of patch i and A_j, as the second phase takes them.
    // They agree within 1e-9 at all but one of ~60 000 seen entries (3.7e-9 apart), and each
    // entry is listed once. (While the walls were in the trees, 8 differed: the defect the
    // closure test names.)
    for (const auto &[scene, h] : {std::pair{room_with_cubes(), 1.0}, std::pair{room_with_resting_cube(), 0.5}}) {
        const PatchMesh mesh = mesh_scene(scene, {.max_edge = h});
        const formfactor::PatchGeometry g(mesh);
        Rng rng(11, 0);
        std::vector<std::pair<std::uint32_t, double>> seen;
        int compared = 0, nonzero = 0, beyond = 0;
        double worst = 0;
        for (std::uint32_t i = 0; i < mesh.radiating_patches; i += 5) {
            formfactor::hemisphere::View view(mesh, g, i);
            const Patch &pi = mesh.patches[i];
            const formfactor::Plane plane_i{pi.normal, glm::dot(pi.normal, pi.centroid)};
            std::vector<std::vector<std::uint32_t>> others(mesh.radiating_patches);  // every patch but i and j
            for (std::uint32_t j = 0; j < mesh.radiating_patches; ++j)
                for (std::uint32_t k = 0; k < mesh.patches.size(); ++k)
                    if (k != i && k != j) others[j].push_back(k);
            for (int p = 0; p < 3; ++p) {
                const Point3 x = g.sample(i, {rng.uniform(), rng.uniform()});
                view.view(x, seen);
                std::vector<double> f(mesh.radiating_patches, 0.0);
                for (std::size_t k = 0; k < seen.size(); ++k) {
                    REQUIRE((k == 0 || seen[k - 1].first < seen[k].first));
                    f[seen[k].first] = seen[k].second;
                }
                for (std::uint32_t j = 0; j < mesh.radiating_patches; ++j) {
                    if (j == i) continue;
                    formfactor::Receiver receiver(g.polygon(j), mesh.patches[j].normal, plane_i);
                    const formfactor::Plane plane_j{mesh.patches[j].normal, glm::dot(mesh.patches[j].normal, mesh.patches[j].centroid)};
                    std::vector<std::uint32_t> occluders;
                    if (!receiver.empty()) formfactor::shaft_occluders(g, g.polygon(i), plane_j, receiver.polygon(), others[j], occluders);
                    const double r = receiver.empty() ? 0.0 : receiver.visible_factor(x, pi.normal, occluders, g);
                    INFO(scene.name << ": from patch " << i << " at (" << x.x << ", " << x.y << ", " << x.z << ") to " << j << ": view "
                                    << f[j] << ", Receiver " << r);
                    REQUIRE(std::abs(f[j] - r) < 1e-6);
                    worst = std::max(worst, std::abs(f[j] - r));
                    ++compared, nonzero += r > 0, beyond += std::abs(f[j] - r) > 1e-9;
                }
            }
        }
        INFO(scene.name << ": " << compared << " entries, " << nonzero << " seen, " << beyond << " differ by more than 1e-9, worst by " << worst);
        REQUIRE(nonzero > 1000);
        REQUIRE(beyond <= nonzero / 10000);
    }
}

TEST_CASE("Receiver: a convex solid casts its outline's shadow, which is its faces' together", "[formfactor][hemisphere]") {
    // Receiver casts a convex solid lying wholly between x and A_j's plane as the hull of its
    // corners' projections, once, instead of its patches one by one. Against the patches one by
    // one (the same geometry with its solids forgotten), from points on every 5th patch of the
    // room with turned solids to every patch, the occluders being those in the shaft from patch i.
    const PatchMesh mesh = mesh_scene(room_with_turned_solids(), {.max_edge = 0.4});
    const formfactor::PatchGeometry g(mesh);
    formfactor::PatchGeometry faces = g;
    for (auto &corners : faces.solid_corners) corners.clear();
    Rng rng(5, 0);
    int compared = 0, shadowed = 0;
    double worst = 0;
    for (std::uint32_t i = 0; i < mesh.radiating_patches; i += 5) {
        const Patch &pi = mesh.patches[i];
        const formfactor::Plane plane_i{pi.normal, glm::dot(pi.normal, pi.centroid)};
        for (int p = 0; p < 2; ++p) {
            const Point3 x = g.sample(i, {rng.uniform(), rng.uniform()});
            for (std::uint32_t j = 0; j < mesh.radiating_patches; ++j) {
                formfactor::Receiver receiver(g.polygon(j), mesh.patches[j].normal, plane_i);
                formfactor::Shaft shaft;
                std::vector<std::uint32_t> occluders;
                if (receiver.empty() || !shaft.build(g.polygon(i), receiver.polygon())) continue;
                g.bvh.collect(shaft, i, j, occluders);
                if (occluders.empty()) continue;
                bool by_solid = false;
                for (std::uint32_t k : occluders) by_solid |= g.shell[k] >= 0 && !g.solid_corners[static_cast<std::size_t>(g.shell[k])].empty();
                const double outline = receiver.visible_factor(x, pi.normal, occluders, g);
                const double one_by_one = receiver.visible_factor(x, pi.normal, occluders, faces);
                const double open = receiver.visible_factor(x, pi.normal, {}, g);
                INFO("from patch " << i << " at (" << x.x << ", " << x.y << ", " << x.z << ") to " << j << ": outline " << outline
                                   << ", faces " << one_by_one << ", unoccluded " << open);
                REQUIRE(std::abs(outline - one_by_one) <= 1e-9 * open + 1e-15);
                if (open > 0) worst = std::max(worst, std::abs(outline - one_by_one) / open);
                ++compared, shadowed += by_solid && one_by_one < open * (1 - 1e-6);
            }
        }
    }
    INFO(compared << " entries with occluders, " << shadowed << " shadowed by a solid, worst relative difference " << worst);
    REQUIRE(shadowed > 500);
}

TEST_CASE("hemisphere: closed shells are found by their edges, and which way they face", "[formfactor][hemisphere]") {
    // The room (normals in) and each floating cube (normals out), faces meshed separately.
    const PatchMesh rooms = mesh_scene(room_with_cubes(), {.max_edge = 0.5});
    const formfactor::PatchGeometry g(rooms);
    REQUIRE(g.shell_outward.size() == 5);
    for (std::uint32_t k = 0; k < rooms.patches.size(); ++k) {
        const bool room = rooms.surfaces[rooms.patches[k].surface].name == "room";
        REQUIRE(g.shell[k] >= 0);
        REQUIRE(g.shell_outward[static_cast<std::size_t>(g.shell[k])] == !room);
    }
    // Open surfaces: two squares, and a box with a face left out that a square beyond it sees
    // into (its opening cannot be capped: the scene lies on both sides of the opening's plane).
    const PatchMesh squares = mesh_scene(squares_with(0, 1, 0, 1, 0.5), {.max_edge = 0.5});
    REQUIRE(formfactor::PatchGeometry(squares).shell_outward.empty());
    const Scene open_box = parse_scene_json(R"({"name": "open", "surfaces": [{"name": "box", "material": {"rho": 0.5}, "type": "box",
        "min": [0,0,0], "max": [1,1,1], "omit": ["+y"]},
        {"name": "beyond", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0, 2, 0], "edge1": [1, 0, 0], "edge2": [0, 0, 1]}]})",
                                            "open", ".");
    const formfactor::PatchGeometry open(mesh_scene(open_box, {.max_edge = 0.5}));
    REQUIRE(open.shell_outward.empty());
    REQUIRE(std::all_of(open.shell.begin(), open.shell.end(), [](int s) { return s < 0; }));
}

namespace {

/// Buildings without bottoms on a ground meshed around their footprints, every edge shared: a
/// 6 × 6 ground, a 2 × 2 × 3 tower and a 1 × 2 × 1 shed; with `bottoms`, the
/// buildings' bottoms too (closed boxes); `floating`: a box without a bottom in the air too.
/// With `unit_ground` the ground is unit squares, whose corners on the walls' lower edges make
/// the mesher triangulate the walls (T-junctions).
Scene buildings_on_ground(bool bottoms, bool floating, bool unit_ground = false) {
    std::ostringstream s;
    s << R"({"name": "block", "materials": {"m": {"rho": 0.5}}, "surfaces": [)";
    // Each face a rectangle of its own (meshed into a grid of quads, its edges matching its
    // neighbours' by position), normals out.
    auto rectangle = [&](const std::string &name, Point3 corner, Vector3 e1, Vector3 e2) {
        s << R"({"name": ")" << name << R"(", "material": "m", "type": "rectangle", "corner": [)" << corner.x << "," << corner.y << ","
          << corner.z << R"(], "edge1": [)" << e1.x << "," << e1.y << "," << e1.z << R"(], "edge2": [)" << e2.x << "," << e2.y << "," << e2.z
          << "]},";
    };
    auto building = [&](const std::string &name, double x0, double y0, double x1, double y1, double h) {
        const double dx = x1 - x0, dy = y1 - y0;
        rectangle(name + "_south", {x0, y0, 0}, {dx, 0, 0}, {0, 0, h});
        rectangle(name + "_east", {x1, y0, 0}, {0, dy, 0}, {0, 0, h});
        rectangle(name + "_north", {x1, y1, 0}, {-dx, 0, 0}, {0, 0, h});
        rectangle(name + "_west", {x0, y1, 0}, {0, -dy, 0}, {0, 0, h});
        rectangle(name + "_roof", {x0, y0, h}, {dx, 0, 0}, {0, dy, 0});
        if (bottoms) rectangle(name + "_bottom", {x0, y0, 0}, {0, dy, 0}, {dx, 0, 0});
    };
    building("tower", 1, 1, 3, 3, 3);
    building("shed", 4, 2, 5, 4, 1);
    if (floating) {  // a box without a bottom in the air
        rectangle("kite_south", {4, 4.5, 2}, {1, 0, 0}, {0, 0, 0.5});
        rectangle("kite_east", {5, 4.5, 2}, {0, 1, 0}, {0, 0, 0.5});
        rectangle("kite_north", {5, 5.5, 2}, {-1, 0, 0}, {0, 0, 0.5});
        rectangle("kite_west", {4, 5.5, 2}, {0, -1, 0}, {0, 0, 0.5});
        rectangle("kite_roof", {4, 4.5, 2.5}, {1, 0, 0}, {0, 1, 0});
    }
    // The ground: rectangles on the lines through the footprints' corners, so that no ground
    // corner lies inside a wall's lower edge (the mesher would then triangulate the wall).
    const std::vector<double> xs = unit_ground ? std::vector<double>{0, 1, 2, 3, 4, 5, 6} : std::vector<double>{0, 1, 3, 4, 5, 6},
                              ys = unit_ground ? std::vector<double>{0, 1, 2, 3, 4, 5, 6} : std::vector<double>{0, 1, 2, 3, 4, 6};
    s << R"({"name": "ground", "material": "m", "type": "mesh", "vertices": [)";
    for (std::size_t y = 0; y < ys.size(); ++y)
        for (std::size_t x = 0; x < xs.size(); ++x) s << (x + y ? "," : "") << "[" << xs[x] << "," << ys[y] << ",0]";
    s << R"(], "faces": [)";
    bool first = true;
    for (std::size_t x = 0; x + 1 < xs.size(); ++x)
        for (std::size_t y = 0; y + 1 < ys.size(); ++y) {
            const double cx = (xs[x] + xs[x + 1]) / 2, cy = (ys[y] + ys[y + 1]) / 2;
            const bool tower = cx > 1 && cx < 3 && cy > 1 && cy < 3, shed = cx > 4 && cx < 5 && cy > 2 && cy < 4;
            if (tower || shed) continue;
            const std::size_t v = xs.size() * y + x;
            s << (first ? "" : ",") << "[" << v << "," << v + 1 << "," << v + 1 + xs.size() << "," << v + xs.size() << "]";
            first = false;
        }
    s << "]}]}";
    return parse_scene_json(s.str(), "block", ".");
}

}  // namespace

TEST_CASE("hemisphere: a building without a bottom on the ground is a closed convex solid, capped", "[formfactor][hemisphere]") {
    const PatchMesh mesh = mesh_scene(buildings_on_ground(false, true), {.max_edge = 0.5});
    const formfactor::PatchGeometry g(mesh);
    auto surface_of = [&](std::uint32_t k) { return mesh.surfaces[mesh.patches[k].surface].name; };
    // The walls share their lower edges with the ground's patches, but fold concavely there:
    // the tower and the shed are shells of their own, each closed by one cap in the ground's
    // plane (normal down, out of the solid); the ground is in none (its cap would lie in its
    // own plane), and neither is the kite (the ground lies below its opening's plane).
    REQUIRE(g.shell_outward.size() == 2);
    std::vector<int> shells;
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k) {
        INFO("patch " << k << " of " << surface_of(k));
        const std::string name = surface_of(k);
        if (name == "ground" || name.starts_with("kite")) {
            REQUIRE(g.shell[k] < 0);
            continue;
        }
        REQUIRE(g.shell[k] >= 0);
        const auto s = static_cast<std::size_t>(g.shell[k]);
        REQUIRE(g.shell_outward[s]);
        REQUIRE(g.shell_caps[s].size() == 1);
        REQUIRE(g.shell_caps[s][0].n.z == Approx(-1).margin(1e-12));
        REQUIRE(g.shell_caps[s][0].d == Approx(0).margin(1e-12));
        REQUIRE(g.shell_planes[s].size() == 6);  // the cap's plane among them
        REQUIRE(g.solid_corners[s].size() == 8);
        if (std::find(shells.begin(), shells.end(), g.shell[k]) == shells.end()) shells.push_back(g.shell[k]);
    }
    REQUIRE(shells.size() == 2);
}

TEST_CASE("hemisphere: a view with capped solids sees what the patches one by one let through", "[formfactor][hemisphere]") {
    // The capped buildings go in the views as outlines with their backs left out; Receiver with
    // every patch clipped one by one (the same geometry, its solids forgotten) knows nothing of
    // caps. From random points on every 4th patch to every patch, the two must agree. On the
    // unit-square ground the walls are triangles, and some leaves that hold them reach the
    // horizon: before their members' boxes cut them first, 1 to 47 entries at a point came out
    // up to 7% off.
    const bool unit_ground = GENERATE(false, true);
    INFO((unit_ground ? "unit-square ground (walls triangulated)" : "ground around the footprints"));
    const PatchMesh mesh = mesh_scene(buildings_on_ground(false, false, unit_ground), {.max_edge = 0.5});
    const formfactor::PatchGeometry g(mesh);
    REQUIRE(g.shell_outward.size() == 2);
    formfactor::PatchGeometry patches = g;
    for (auto &corners : patches.solid_corners) corners.clear();
    Rng rng(13, 0);
    std::vector<std::pair<std::uint32_t, double>> seen;
    int nonzero = 0, beyond = 0;
    double worst = 0;
    for (std::uint32_t i = 0; i < mesh.radiating_patches; i += 4) {
        formfactor::hemisphere::View view(mesh, g, i);
        const Patch &pi = mesh.patches[i];
        const formfactor::Plane plane_i{pi.normal, glm::dot(pi.normal, pi.centroid)};
        for (int p = 0; p < 2; ++p) {
            const Point3 x = g.sample(i, {rng.uniform(), rng.uniform()});
            view.view(x, seen);
            std::vector<double> f(mesh.radiating_patches, 0.0);
            for (const auto &[j, v] : seen) f[j] = v;
            for (std::uint32_t j = 0; j < mesh.radiating_patches; ++j) {
                if (j == i) continue;
                formfactor::Receiver receiver(g.polygon(j), mesh.patches[j].normal, plane_i);
                if (receiver.empty()) {
                    REQUIRE(f[j] == 0);
                    continue;
                }
                const formfactor::Plane plane_j{mesh.patches[j].normal, glm::dot(mesh.patches[j].normal, mesh.patches[j].centroid)};
                std::vector<std::uint32_t> others, occluders;
                for (std::uint32_t k = 0; k < mesh.patches.size(); ++k)
                    if (k != i && k != j) others.push_back(k);
                formfactor::shaft_occluders(patches, g.polygon(i), plane_j, receiver.polygon(), others, occluders);
                const double r = receiver.visible_factor(x, pi.normal, occluders, patches);
                INFO("from patch " << i << " at (" << x.x << ", " << x.y << ", " << x.z << ") to " << j << ": view " << f[j] << ", one by one " << r);
                REQUIRE(std::abs(f[j] - r) < 1e-6);
                worst = std::max(worst, std::abs(f[j] - r));
                nonzero += r > 0, beyond += std::abs(f[j] - r) > 1e-9;
            }
        }
    }
    INFO(nonzero << " seen entries, " << beyond << " differ by more than 1e-9, worst by " << worst);
    REQUIRE(nonzero > 10000);
    REQUIRE(beyond <= nonzero / 10000);
}

TEST_CASE("hemisphere: convex solids by their planes, and faces of patches that go in the trees whole", "[formfactor][hemisphere]") {
    // A room (normals in: its solid is the room's inside) around an L-shaped prism (normals out,
    // not convex) and a box (convex), at --max-edge 0.5.
    const Scene scene = parse_scene_json(R"({"name": "solids", "materials": {"m": {"rho": 0.5, "E": 1}}, "surfaces": [
      {"name": "room", "material": "m", "type": "box", "min": [-1, -1, -1], "max": [5, 2, 3], "normals": "inward"},
      {"name": "box", "material": "m", "type": "box", "min": [3, 0, 0], "max": [4, 1.5, 1]},
      {"name": "L", "material": "m", "type": "mesh",
       "vertices": [[0,0,0], [2,0,0], [2,0,1], [1,0,1], [1,0,2], [0,0,2], [0,1,0], [2,1,0], [2,1,1], [1,1,1], [1,1,2], [0,1,2]],
       "faces": [[0,1,2,3,4,5], [11,10,9,8,7,6], [0,6,7,1], [1,7,8,2], [2,8,9,3], [3,9,10,4], [4,10,11,5], [5,11,6,0]]}]})",
                                         "solids", ".");
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 0.5});
    const formfactor::PatchGeometry g(mesh);
    auto surface_of = [&](std::uint32_t k) { return mesh.surfaces[mesh.patches[k].surface].name; };
    REQUIRE(g.shell_planes.size() == 3);
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k) {
        REQUIRE(g.shell[k] >= 0);
        const std::vector<formfactor::Plane> &planes = g.shell_planes[static_cast<std::size_t>(g.shell[k])];
        INFO("patch " << k << " of " << surface_of(k));
        REQUIRE(planes.size() == (surface_of(k) == "L" ? 0u : 6u));
        // The planes face out of the solid: the room's out of its inside, against its normals.
        for (const formfactor::Plane &h : planes)
            for (const Point3 &p : g.polygon(k)) REQUIRE(h.side(p) <= 1e-9 * g.scene_diagonal);
        if (surface_of(k) == "room")
            REQUIRE(std::any_of(planes.begin(), planes.end(), [&](const formfactor::Plane &h) { return glm::dot(h.n, mesh.patches[k].normal) < -0.999; }));
        // Solids: the box alone (the room's normals point in, the L is not convex), by its 8
        // corners, each on 3 of its planes; the views put it in whole as its outline.
        const std::vector<Point3> &corners = g.solid_corners[static_cast<std::size_t>(g.shell[k])];
        REQUIRE(corners.size() == (surface_of(k) == "box" ? 8u : 0u));
        for (std::size_t c = 0; c < corners.size(); ++c) {
            REQUIRE(std::popcount(g.solid_corner_planes[static_cast<std::size_t>(g.shell[k])][c]) == 3);
            REQUIRE((corners[c].x == 3 || corners[c].x == 4));
            REQUIRE((corners[c].y == 0 || corners[c].y == 1.5));
            REQUIRE((corners[c].z == 0 || corners[c].z == 1));
        }
    }
    // Faces: the box's sides and the L's (grids of patches), not the L's ends (not convex) and
    // not the room's walls (they cannot block). Each face's polygon is the union of its patches.
    std::vector<int> faces_of(mesh.surfaces.size(), 0);
    for (std::size_t f = 0; f < g.face_patches.size(); ++f) {
        const std::vector<std::uint32_t> &patches = g.face_patches[f];
        REQUIRE(patches.size() >= 2);
        double area = 0;
        for (std::uint32_t k : patches) {
            REQUIRE(g.face[k] == static_cast<int>(f));
            REQUIRE(mesh.patches[k].surface == mesh.patches[patches[0]].surface);
            REQUIRE(glm::length(mesh.patches[k].normal - mesh.patches[patches[0]].normal) < 1e-12);
            area += mesh.patches[k].area;
        }
        REQUIRE(g.face_polygon[f].size() == 4);
        REQUIRE(std::abs(glm::length(vector_area(g.face_polygon[f])) - area) < 1e-9 * area);
        REQUIRE(glm::dot(vector_area(g.face_polygon[f]), mesh.patches[patches[0]].normal) > 0);
        ++faces_of[mesh.patches[patches[0]].surface];
    }
    REQUIRE(faces_of == std::vector<int>{0, 6, 6});
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k)
        if (surface_of(k) == "L" && std::abs(std::abs(mesh.patches[k].normal.y) - 1) < 1e-12) REQUIRE(g.face[k] < 0);
    // The trees, with the faces in them whole, see in every direction what a ray hits first.
    REQUIRE(check_against_rays(scene, 0.5, 5) > 3000);
}

TEST_CASE("hemisphere: agrees with adaptive on an obstructed room to 1e-4 on every surface pair", "[formfactor][hemisphere]") {
    // Two independent exact-visibility estimators (shafts and polygon subtraction per pair, and
    // one hidden-surface tree per point) must agree to the accuracy the benchmark asks for.
    // (Their own error estimates do not bound the difference: adaptive's rows sum to 1 only
    // within ~5e-5 here, windows its first nodes miss, while hemisphere's do within 1e-6.)
    const Scene scene = room_with_cubes();
    const Run hemi = run_method(scene, Method::hemisphere, 1.5, 1e-4);
    const Run adap = run_method(scene, Method::adaptive, 1.5, 1e-4);
    // The tolerance holds for every entry's own error estimate (the region budget is not spent here).
    double largest_estimate = 0;
    for (std::size_t i = 0; i < hemi.F.size(); ++i)
        hemi.F.for_each_in_row(i, [&](std::size_t, double, double e) { largest_estimate = std::max(largest_estimate, e); });
    INFO("largest error estimate " << largest_estimate);
    REQUIRE(largest_estimate <= 1e-4);
    double least = 0;
    for (std::size_t i = 0; i < hemi.F.size(); ++i) hemi.F.for_each_in_row(i, [&](std::size_t, double f, double) { least = std::min(least, f); });
    REQUIRE(least == 0.0);
    int compared = 0;
    double worst = 0;
    for (Eigen::Index g = 0; g < hemi.S.F.rows(); ++g)
        for (Eigen::Index h = 0; h < hemi.S.F.cols(); ++h) {
            if (hemi.S.F(g, h) == 0 && adap.S.F(g, h) == 0) continue;  // the pair cannot see each other
            worst = std::max(worst, std::abs(hemi.S.F(g, h) - adap.S.F(g, h)));
            ++compared;
        }
    INFO(compared << " surface pairs, worst |difference| = " << worst);
    REQUIRE(compared >= 90);
    REQUIRE(worst < 1e-4);
}

TEST_CASE("hemisphere: no random numbers: the same bits for any thread count, dense equals sparse, one entry replayed",
          "[formfactor][hemisphere]") {
    const Scene scene = room_with_cubes();
    const Run one = run_method(scene, Method::hemisphere, 2.0, 1e-3, 0, 1, formfactor::Storage::dense);
    const Run two = run_method(scene, Method::hemisphere, 2.0, 1e-3, 0, 2, formfactor::Storage::dense);
    const Run sparse = run_method(scene, Method::hemisphere, 2.0, 1e-3, 0, 2, formfactor::Storage::sparse);
    REQUIRE(one.F.dense_F_ == two.F.dense_F_);
    REQUIRE(one.F.dense_E_ == two.F.dense_E_);
    REQUIRE(Eigen::MatrixXd(sparse.F.sparse_F_) == Eigen::MatrixXd(one.F.dense_F_));
    REQUIRE(Eigen::MatrixXd(sparse.F.sparse_E_) == Eigen::MatrixXd(one.F.dense_E_));
    const auto quads = one.mesh.index_quads();
    const RayScene rays(one.mesh.vertices, quads);
    formfactor::Options o;
    o.method = Method::hemisphere;
    o.tolerance = 1e-3;
    for (auto [i, j] : {std::pair{3u, 40u}, std::pair{40u, 3u}}) {
        const formfactor::Estimate e = formfactor::estimate_pair(one.mesh, i, j, rays, o);
        REQUIRE(e.value == one.F.value(i, j));
        REQUIRE(e.std_error == one.F.std_error(i, j));
    }
}

namespace {

/// A street canyon: a floor W × L (z = 0, x ∈ [0, W]) between walls of height H at x = 0 and
/// x = W facing in; `walls` 1 keeps the west wall only (a strip of ground beside a long wall).
/// Open at the top and the ends: the sky takes the rest.
Scene street_canyon(double w, double h, double l, int walls) {
    std::ostringstream s;
    s << R"({"name": "canyon", "materials": {"m": {"rho": 0.5}}, "surfaces": [)"
      << R"({"name": "floor", "material": "m", "type": "rectangle", "corner": [0,0,0], "edge1": [)" << w << R"(,0,0], "edge2": [0,)" << l
      << R"(,0]}, {"name": "west", "material": "m", "type": "rectangle", "corner": [0,0,0], "edge1": [0,)" << l << R"(,0], "edge2": [0,0,)" << h
      << "]}";
    if (walls == 2)
        s << R"(, {"name": "east", "material": "m", "type": "rectangle", "corner": [)" << w << R"(,0,0], "edge1": [0,0,)" << h
          << R"(], "edge2": [0,)" << l << ",0]}";
    s << "]}";
    return parse_scene_json(s.str(), "canyon", ".");
}

}  // namespace

TEST_CASE("hemisphere: sky view factors of street canyons and of a ground strip beside a wall against Howell's closed forms", "[formfactor][hemisphere]") {
    // Floor to wall: C-14 (perpendicular rectangles sharing the edge L); wall to wall: C-11
    // (parallel, directly opposed); wall to floor by reciprocity. Each surface's sky, 1 − its
    // row, must be the closed form within the surface's error estimate (summed over its
    // entries), and that estimate within the tolerance's reach.
    struct Case {
        double w, h, l;
        int walls;
    };
    for (const Case c : {Case{1, 0.5, 10, 2}, Case{1, 1, 10, 2}, Case{1, 2, 10, 2}, Case{2, 1, 8, 1}}) {
        const double max_edge = c.w / 4, tolerance = 1e-5;
        const auto r = test::run_method(street_canyon(c.w, c.h, c.l, c.walls), formfactor::Method::hemisphere, max_edge, tolerance);
        const double floor_wall = analytic::perpendicular_rectangles(c.h, c.w, c.l);
        const double wall_floor = c.w / c.h * floor_wall, wall_wall = c.walls == 2 ? analytic::parallel_rectangles(c.h, c.l, c.w) : 0.0;
        const std::map<std::string, double> sky{{"floor", 1 - c.walls * floor_wall}, {"west", 1 - wall_floor - wall_wall}, {"east", 1 - wall_floor - wall_wall}};
        for (std::size_t g = 0; g < r.S.names.size(); ++g) {
            double sum = 0, error = 0;
            for (std::size_t k = 0; k < r.S.names.size(); ++k) sum += r.S.F(g, k), error += r.S.E(g, k);
            INFO("W " << c.w << ", H " << c.h << ", L " << c.l << ", " << c.walls << " walls: " << r.S.names[g] << "'s sky off by "
                      << (1 - sum) - sky.at(r.S.names[g]) << " ± " << error << " from " << sky.at(r.S.names[g]));
            REQUIRE(std::abs((1 - sum) - sky.at(r.S.names[g])) <= error + 1e-12);
            REQUIRE(error < 50 * tolerance);
        }
    }
}

TEST_CASE("hemisphere: a table leg open at both ends is capped by the floor's side and by the table above it", "[formfactor][hemisphere]") {
    // The leg's lower loop has the whole scene above its plane; its upper one lies under the
    // table's underside (a blocking face that holds it). A second leg stops short of the table:
    // its upper loop has the scene on both sides and nothing holds it, so it stays open.
    const Scene scene = parse_scene_json(R"({"name": "table", "materials": {"m": {"rho": 0.5}}, "surfaces": [
      {"name": "floor", "material": "m", "type": "rectangle", "corner": [-1, -1, 0], "edge1": [3, 0, 0], "edge2": [0, 3, 0]},
      {"name": "top", "material": "m", "type": "box", "min": [0, 0, 0.7], "max": [1, 1, 0.75]},
      {"name": "leg", "material": "m", "type": "box", "min": [0.1, 0.1, 0], "max": [0.15, 0.15, 0.7], "omit": ["-z", "+z"]},
      {"name": "short", "material": "m", "type": "box", "min": [0.8, 0.8, 0], "max": [0.85, 0.85, 0.6], "omit": ["-z", "+z"]}]})",
                                         "table", ".");
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 0.25});
    const formfactor::PatchGeometry g(mesh);
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k) {
        const std::string name = mesh.surfaces[mesh.patches[k].surface].name;
        INFO("patch " << k << " of " << name);
        if (name == "short" || name == "floor") {
            REQUIRE(g.shell[k] < 0);
            continue;
        }
        REQUIRE(g.shell[k] >= 0);
        const auto s = static_cast<std::size_t>(g.shell[k]);
        REQUIRE(g.solid_corners[s].size() == 8);
        if (name == "leg") {
            REQUIRE(g.shell_caps[s].size() == 2);
            for (const formfactor::Plane &h : g.shell_caps[s])
                REQUIRE(((h.n.z == Approx(-1) && h.d == Approx(0).margin(1e-12)) || (h.n.z == Approx(1) && h.d == Approx(0.7))));
        }
    }
}

TEST_CASE("hemisphere: a floor patch under a table leg and a chair leg keeps its estimates within the tolerance", "[formfactor][hemisphere]") {
    // The office room of bench/view_factor_scenes.py, at 1/3 m: the floor patch [3.33, 3.67] ×
    // [1.33, 1.67] has a table leg standing on it and a chair leg across its edge, 7 cut planes
    // and 50 pieces. The legs' vertical edges line up with the walls' patches' (kinks), each
    // kink's slope jump measured at three points of its chord and taken along all of it, and
    // the chords run to the legs' feet: the cells beside the legs counted up to 40 times their
    // value, some with no occluder in their shafts, and the entries to the south wall ran out of
    // regions at estimates up to 0.0128 (0.0034039 ± 0.0128 against 0.0034051). Now a cell's
    // error is at most what f_j's range allows (enclosing_bound), and kinks count only where the
    // cell's shaft holds an occluder. Every entry's estimate within 3 × the tolerance (a few run
    // out of regions a little over it), the largest ones against `adaptive` at 1e-9.
    const Scene scene = parse_scene_json(R"({"name": "office", "materials": {"m": {"rho": 0.5}}, "surfaces": [
      {"name": "room", "material": "m", "type": "box", "min": [0, 0, 0], "max": [6, 4, 3], "normals": "inward"},
      {"name": "table_top", "material": "m", "type": "box", "min": [2, 1.5, 0.71], "max": [3.6, 2.4, 0.75]},
      {"name": "leg1", "material": "m", "type": "box", "min": [2, 1.5, 0], "max": [2.05, 1.55, 0.71], "omit": ["-z", "+z"]},
      {"name": "leg2", "material": "m", "type": "box", "min": [3.55, 1.5, 0], "max": [3.6, 1.55, 0.71], "omit": ["-z", "+z"]},
      {"name": "leg3", "material": "m", "type": "box", "min": [2, 2.35, 0], "max": [2.05, 2.4, 0.71], "omit": ["-z", "+z"]},
      {"name": "leg4", "material": "m", "type": "box", "min": [3.55, 2.35, 0], "max": [3.6, 2.4, 0.71], "omit": ["-z", "+z"]},
      {"name": "seat", "material": "m", "type": "box", "min": [3, 0.9, 0.42], "max": [3.45, 1.35, 0.45]},
      {"name": "chair_leg", "material": "m", "type": "box", "min": [3.41, 1.31, 0], "max": [3.45, 1.35, 0.42], "omit": ["-z", "+z"]},
      {"name": "chair_back", "material": "m", "type": "box", "min": [3, 0.9, 0.45], "max": [3.45, 0.93, 0.95], "omit": ["-z"]}]})",
                                         "office", ".");
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 1.0 / 3});
    const formfactor::PatchGeometry g(mesh);
    std::uint32_t i = 0;
    while (!(mesh.surfaces[mesh.patches[i].surface].name == "room" && glm::length(mesh.patches[i].centroid - Point3(3.5, 1.5, 0)) < 1e-6)) {
        ++i;
        REQUIRE(i < mesh.patches.size());
    }
    const formfactor::Options options{.method = Method::hemisphere, .tolerance = 1e-4};
    std::vector<formfactor::RowEntry> row = formfactor::hemisphere_row(mesh, g, i, options);
    std::sort(row.begin(), row.end(), [](const auto &a, const auto &b) { return a.E > b.E; });
    INFO("row " << i << ": " << row.size() << " entries, the largest estimate " << row.front().E);
    REQUIRE(row.size() > 500);
    REQUIRE(row.front().E <= 3 * options.tolerance);
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    for (std::size_t k = 0; k < 6; ++k) {
        const formfactor::RowEntry &e = row[k];
        const formfactor::Estimate exact = formfactor::estimate_pair(mesh, i, e.j, rays, {.method = Method::adaptive, .tolerance = 1e-9});
        INFO("entry " << i << ", " << e.j << " (" << mesh.surfaces[mesh.patches[e.j].surface].name << "): F " << e.F << " ± " << e.E << ", adaptive "
                      << exact.value << " ± " << exact.std_error);
        REQUIRE(std::abs(e.F - exact.value) <= e.E + exact.std_error);
    }
}
