// The `adaptive` estimator (exact visibility by polygon clipping) and the shaft culling under it.
// Checked against closed forms (the analytic scenes, a fully hidden pair, an enclosure inside an
// enclosure), against the `rays` estimator on an obstructed room (5σ), and the shaft against
// brute force: every segment that hits a polygon must have it reported.
#include "core/rng.h"
#include "formfactor/analytic.h"
#include "formfactor/estimators.h"
#include "formfactor/quadrature.h"
#include "formfactor/receiver.h"
#include "formfactor/shaft.h"
#include "formfactor_runs.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

using namespace lambert;
using formfactor::Method;

namespace {

using Run = test::FormFactorRun;
using test::room_with_cubes;
using test::run_method;
using test::squares_with;
using test::surface_index;

/// Random polygons in a box of half side 2, alternately triangles and parallelograms whose
/// edges have coordinates within ±edge: corners and corner counts, as PolygonBvh takes them.
struct RandomPolygons {
    std::vector<std::array<Point3, 4>> corners;
    std::vector<int> count;
    RandomPolygons(Rng &rng, int n, double edge) {
        for (int k = 0; k < n; ++k) {
            const Point3 o = random_point(rng, 2), e1 = random_point(rng, edge), e2 = random_point(rng, edge);
            if (k % 2) corners.push_back({o, o + e1, o + e1 + e2, o + e2}), count.push_back(4);
            else corners.push_back({o, o + e1, o + e2, o}), count.push_back(3);
        }
    }
    /// A point uniform in the cube [−s, s]³.
    static Point3 random_point(Rng &rng, double s) {
        return Point3(s * (2 * rng.uniform() - 1), s * (2 * rng.uniform() - 1), s * (2 * rng.uniform() - 1));
    }
};

/// A closed 4 × 3 × 5 room (normals inward) with a 1 × 1 × 1 cube in it (normals outward).
Scene room_with_cube() {
    return parse_scene_json(R"({"name": "nested", "surfaces": [
      {"name": "room", "material": {"rho": 0.5, "E": 1}, "type": "box", "min": [0, 0, 0], "max": [4, 3, 5], "normals": "inward"},
      {"name": "cube", "material": {"rho": 0.5}, "type": "box", "min": [1.2, 0.7, 2.1], "max": [2.2, 1.7, 3.1]}]})",
                            "nested", ".");
}

/// The one patch of the surface called `name` (meshed whole).
std::uint32_t patch_named(const PatchMesh &mesh, const std::string &name) {
    std::uint32_t found = 0, count = 0;
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k)
        if (mesh.surfaces[mesh.patches[k].surface].name == name) found = k, ++count;
    REQUIRE(count == 1);
    return found;
}

/// A floor [0.3, 0.7] × [0, 0.04] (facing up) under two obstruction plates at height 1 with a
/// slit x ∈ (0.49, 0.51) between them, and a strip [0.49, 0.51] × [0, 1] at height 2 facing down,
/// over the slit. The floor is the smaller patch, so `adaptive` integrates over it.
Scene slit() {
    return parse_scene_json(R"({"name": "slit", "surfaces": [
      {"name": "floor", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0.3,0,0], "edge1": [0.4,0,0], "edge2": [0,0.04,0]},
      {"name": "left", "material": {"rho": 0.5}, "type": "rectangle", "obstruction_only": true, "corner": [-1,-1,1], "edge1": [1.49,0,0], "edge2": [0,3,0]},
      {"name": "right", "material": {"rho": 0.5}, "type": "rectangle", "obstruction_only": true, "corner": [0.51,-1,1], "edge1": [1.49,0,0], "edge2": [0,3,0]},
      {"name": "strip", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0.49,0,2], "edge1": [0,1,0], "edge2": [0.02,0,0]}]})",
                            "slit", ".");
}

/// F(floor → strip) of slit() by its own closed form. A segment from (x, y, 0) to (q, v, 2)
/// crosses height 1 at the midpoint, so it passes the slit where x + q ∈ (0.98, 1.02), whatever
/// y and v. The kernel 4 / (π (a² + t²)²), a² = 4 + (q − x)², t = v − y, integrated over
/// y ∈ [0, 0.04] and v ∈ [0, 1] is ∫ w(t) 4 / (π (a² + t²)²) dt with w(t) the length of the y
/// for which y + t ∈ [0, 1] (t + 0.04 on [−0.04, 0], 0.04 on [0, 0.96], 1 − t on [0.96, 1]), in
/// closed form piece by piece. That leaves the parallelogram q ∈ [0.49, 0.51],
/// x ∈ [0.98 − q, 1.02 − q], taken by a 16 × 16 Gauss rule (the integrand is smooth there). With
/// `through_slit` false, the whole of x ∈ [0.3, 0.7]: the factor without the plates.
double slit_factor(bool through_slit) {
    auto g = [](double d) {
        const double a2 = 4 + d * d, a = std::sqrt(a2);
        auto P = [&](double t) { return t / (2 * a2 * (a2 + t * t)) + std::atan(t / a) / (2 * a2 * a); };  // ∫ dt / (a² + t²)²
        auto Q = [&](double t) { return -1 / (2 * (a2 + t * t)); };                                        // ∫ t dt / (a² + t²)²
        const double pieces[3][4] = {{-0.04, 0, 0.04, 1}, {0, 0.96, 0.04, 0}, {0.96, 1, 1, -1}};  // t from, to, w = α + β t
        double sum = 0;
        for (const auto &p : pieces) sum += p[2] * (P(p[1]) - P(p[0])) + p[3] * (Q(p[1]) - Q(p[0]));
        return 4 / std::numbers::pi * sum;
    };
    const std::array<Point3, 4> region = through_slit ? std::array<Point3, 4>{Point3(0.49, 0.49, 0), Point3(0.51, 0.47, 0), Point3(0.51, 0.51, 0), Point3(0.49, 0.53, 0)}
                                                      : std::array<Point3, 4>{Point3(0.49, 0.3, 0), Point3(0.51, 0.3, 0), Point3(0.51, 0.7, 0), Point3(0.49, 0.7, 0)};
    const double area = glm::length(vector_area(region));
    std::vector<quadrature::Node> nodes;
    quadrature::patch_rule(region, 16, nodes);
    double sum = 0;
    for (const quadrature::Node &n : nodes) sum += n.w * g(n.x.x - n.x.y);  // (q, x) as the node's (x, y)
    return sum * area / (0.4 * 0.04);  // over the floor's area
}

}  // namespace

TEST_CASE("adaptive: light through a slit that none of the nodes sees counts in the estimate", "[formfactor][adaptive]") {
    // Only the floor's points with x ∈ (0.47, 0.53) see the strip: every node of the 2 × 2 rule
    // on the floor (x = 0.384, 0.616) and of its quarters' (0.342, 0.458, 0.542, 0.658) lies
    // outside that band, so the rules agree on 0 (46dc664 gave 0 ± 0). The region now counts the
    // factor to what the plates' umbrae leave of the strip as its error (Receiver::lit_bound),
    // and the refinement finds the band.
    const double exact = slit_factor(true);
    const Run r = run_method(slit(), Method::adaptive, 4, 1e-4);
    const int floor = surface_index(r.S, "floor"), strip = surface_index(r.S, "strip");
    INFO("F(floor → strip) = " << r.S.F(floor, strip) << " ± " << r.S.E(floor, strip) << ", exact " << exact);
    REQUIRE(exact > 1e-4);
    REQUIRE(std::abs(r.S.F(floor, strip) - exact) <= r.S.E(floor, strip) + 1e-12 * exact);
    // The bounds of the cells along the band's edges shrink like their size, so the refinement
    // ends at the 1024-region budget, short of the tolerance (3.4e-7, 0.25 % of the entry).
    REQUIRE(r.S.E(floor, strip) <= 1e-2 * exact);
}

TEST_CASE("receiver: the blockers' umbrae bound what a region may see", "[formfactor][adaptive]") {
    const PatchMesh mesh = mesh_scene(slit(), {.max_edge = 4});
    const formfactor::PatchGeometry g(mesh);
    const std::uint32_t floor_patch = patch_named(mesh, "floor"), strip = patch_named(mesh, "strip");
    const std::vector<std::uint32_t> plates{patch_named(mesh, "left"), patch_named(mesh, "right")};
    formfactor::Receiver receiver(g.polygon(strip), mesh.patches[strip].normal, formfactor::plane_of(mesh.patches[floor_patch]));
    const Normal3 up(0, 0, 1);
    // The floor sees the strip through the slit: the bound lies between the exact factor and the
    // factor without the plates.
    const formfactor::Region floor = formfactor::Region::of(g.polygon(floor_patch));
    REQUIRE(receiver.lit_part(floor.corners.span(), plates, g));
    const double bound = receiver.lit_bound(floor, up, plates, g);
    INFO("bound " << bound << ", exact " << slit_factor(true) << ", unoccluded " << slit_factor(false));
    REQUIRE(bound >= slit_factor(true));
    REQUIRE(bound <= slit_factor(false) * (1 + 1e-9));
    // The floor's points with x < 0.47 see none of it, and the umbrae prove it for a region up to
    // x = 0.4 (the left plate hides from (0.4, y) every point of height 2 with x < 0.58); a
    // region across the band sees some.
    auto quad = [](double x0, double x1) {
        return std::array<Point3, 4>{Point3(x0, 0, 0), Point3(x1, 0, 0), Point3(x1, 1, 0), Point3(x0, 1, 0)};
    };
    REQUIRE_FALSE(receiver.lit_part(quad(0, 0.4), plates, g));
    REQUIRE_FALSE(receiver.lit_part(quad(0.6, 1), plates, g));
    REQUIRE(receiver.lit_part(quad(0.4, 0.6), plates, g));
    REQUIRE(receiver.lit_bound(formfactor::Region::of(quad(0, 0.4), 0.4), up, plates, g) == 0);
}

TEST_CASE("receiver: the occluders' penumbrae bound what their shadows can take from a region", "[formfactor][adaptive]") {
    const PatchMesh mesh = mesh_scene(slit(), {.max_edge = 4});
    const formfactor::PatchGeometry g(mesh);
    const std::uint32_t floor_patch = patch_named(mesh, "floor"), strip = patch_named(mesh, "strip");
    const std::vector<std::uint32_t> left{patch_named(mesh, "left")};
    formfactor::Receiver receiver(g.polygon(strip), mesh.patches[strip].normal, formfactor::plane_of(mesh.patches[floor_patch]));
    const Normal3 up(0, 0, 1);
    // What the left plate takes from a region's view of the strip, ∫ (factor to the strip − f),
    // and the factor to the strip, by a 64 × 64 grid of 2 × 2 Gauss rules.
    auto integrals = [&](const formfactor::Region &region) {
        std::vector<formfactor::Region> grid{region};
        for (int level = 0; level < 6; ++level) {
            std::vector<formfactor::Region> finer;
            for (const formfactor::Region &r : grid)
                for (const formfactor::Region &c : formfactor::split(r)) finer.push_back(c);
            grid = std::move(finer);
        }
        double hidden = 0, unoccluded = 0;
        std::vector<quadrature::Node> nodes;
        for (const formfactor::Region &r : grid) {
            quadrature::patch_rule(r.corners.span(), 2, nodes);
            for (const quadrature::Node &n : nodes) {
                const double U = analytic::contour_sum(n.x, up, receiver.polygon());
                hidden += n.w * r.fraction * (U - receiver.visible_factor(n.x, up, left, g));
                unoccluded += n.w * r.fraction * U;
            }
        }
        return std::pair{hidden, unoccluded};
    };
    auto quad = [](double x0, double x1, double z) {
        return std::array<Point3, 4>{Point3(x0, 0, z), Point3(x1, 0, z), Point3(x1, 0.04, z), Point3(x0, 0.04, z)};
    };
    // Over the whole floor the plate's penumbra covers the strip; over x ∈ [0.48, 0.5] (from
    // x it hides the strip's points q < 0.98 − x, half of it at most) only half of it.
    for (const formfactor::Region &region : {formfactor::Region::of(g.polygon(floor_patch)), formfactor::Region::of(quad(0.48, 0.5, 0), 0.05)}) {
        const auto [hidden, unoccluded] = integrals(region);
        const std::optional<double> bound = receiver.penumbra_bound(region, up, left, g);
        INFO("hidden " << hidden << ", bound " << bound.value_or(-1) << ", unoccluded " << unoccluded);
        REQUIRE(bound);
        REQUIRE(hidden > 0);
        REQUIRE(*bound >= hidden);
        REQUIRE(*bound <= unoccluded * (1 + 1e-6));
        if (region.fraction < 1) REQUIRE(*bound < 0.75 * unoccluded);
    }
    // A region whose penumbrae miss the strip: the floor's part x ≤ 0.35 sees the strip's
    // shadow of the right plate nowhere (a segment from x to q crosses height 1 at (x + q) / 2 ≤ 0.43).
    const std::vector<std::uint32_t> right{patch_named(mesh, "right")};
    REQUIRE(receiver.penumbra_bound(formfactor::Region::of(quad(0.3, 0.35, 0), 0.125), up, right, g) == 0.0);
    // A region above the plates' level: a plate behind it (as high above the strip's plane or
    // higher) would have an unbounded penumbra, and no bound is claimed.
    REQUIRE_FALSE(receiver.penumbra_bound(formfactor::Region::of(quad(0.3, 0.7, 1.5), 1.0), up, left, g));
}

TEST_CASE("receiver: a fin standing on the base hides the base beyond it from a fin face whose foot lies on the base", "[formfactor][adaptive]") {
    // A fin face at x = 0.026 (facing +x, its bottom edge on the base plane z = 0), a fin at
    // x = 0.05 as tall, and base patches beyond it and before it. The face's bottom corners lie in
    // the base's plane: their shadows are the limits from just above them, the base behind the
    // fin's foot (Receiver::foot_shadow). With them the umbra covers the base beyond.
    const PatchMesh mesh = mesh_scene(parse_scene_json(R"({"name": "fins", "surfaces": [
      {"name": "face", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0.026,0,0], "edge1": [0,0.1,0], "edge2": [0,0,0.1]},
      {"name": "fin", "material": {"rho": 0.5}, "type": "rectangle", "obstruction_only": true, "corner": [0.05,-0.1,0], "edge1": [0,0.3,0], "edge2": [0,0,0.1]},
      {"name": "beyond", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0.076,0,0], "edge1": [0.024,0,0], "edge2": [0,0.1,0]},
      {"name": "before", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0.03,0,0], "edge1": [0.015,0,0], "edge2": [0,0.1,0]}]})",
                                                       "fins", "."),
                                     {.max_edge = 1});
    const formfactor::PatchGeometry g(mesh);
    const std::uint32_t face = patch_named(mesh, "face"), beyond = patch_named(mesh, "beyond"), before = patch_named(mesh, "before");
    const std::vector<std::uint32_t> fin{patch_named(mesh, "fin")};
    for (const std::uint32_t j : {beyond, before}) {
        formfactor::Receiver receiver(g.polygon(j), mesh.patches[j].normal, formfactor::plane_of(mesh.patches[face]));
        INFO("receiver " << mesh.surfaces[mesh.patches[j].surface].name);
        REQUIRE(receiver.lit_part(g.polygon(face), fin, g) == (j == before));
    }
    // And adaptive proves the pair hidden whole.
    formfactor::PairDebug debug;
    REQUIRE(formfactor::adaptive_pair(mesh, g, face, beyond, formfactor::Options{.method = Method::adaptive, .tolerance = 1e-5}, &debug).ij.value == 0);
    REQUIRE(debug.umbra);
}

TEST_CASE("receiver: a block hides a floor patch that runs under it, the part under it included", "[formfactor][adaptive]") {
    // The Cornell box's short block (its five faces, standing on the floor y = 0: its bottom a
    // cap), a floor patch that reaches under it, and a patch of the wall x = 0 on the block's
    // other side. Every segment from the wall patch to the floor patch passes through the block,
    // and only the block as a whole proves it: the floor patch's corner (276, 0, 139.8) lies
    // under it, and no face alone hides the floor beyond.
    const PatchMesh mesh = mesh_scene(parse_scene_json(R"({"name": "block", "surfaces": [
      {"name": "wall", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0,137.2,139.8], "edge1": [0,137.2,0], "edge2": [0,0,139.8]},
      {"name": "floor", "material": {"rho": 0.5}, "type": "quad", "vertices": [[414.6,0,0], [276.4,0,0], [276,0,139.8], [414,0,139.8]]},
      {"name": "block", "material": {"rho": 0.5}, "type": "mesh",
       "vertices": [[130,165,65], [82,165,225], [240,165,272], [290,165,114], [130,0,65], [82,0,225], [240,0,272], [290,0,114]],
       "faces": [[0,1,2,3], [7,3,2,6], [4,0,3,7], [5,1,0,4], [6,2,1,5]]}]})",
                                                       "block", "."),
                                     {.max_edge = 1000});
    const formfactor::PatchGeometry g(mesh);
    const std::uint32_t wall = patch_named(mesh, "wall"), floor_patch = patch_named(mesh, "floor");
    std::vector<std::uint32_t> block;
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k)
        if (k != wall && k != floor_patch) block.push_back(k);
    // The block's planes (normals out), by hand from its faces.
    std::vector<formfactor::Plane> planes;
    for (const std::uint32_t k : block) planes.push_back(formfactor::plane_of(mesh.patches[k]));
    auto under_block = [&](const Point3 &p) {
        return std::all_of(planes.begin(), planes.end(), [&](const formfactor::Plane &h) { return h.side(p) < 0; }) && p.y == 0;
    };
    REQUIRE(std::any_of(g.polygon(floor_patch).begin(), g.polygon(floor_patch).end(), under_block));
    // The reference: each of 24² × 24² segments between grid points of the two patches crosses
    // the block's inside over a positive length (the segment clipped to each plane's inner side).
    auto grid = [](std::span<const Point3> p, int n) {  // midpoints of an n × n grid on a quadrilateral
        std::vector<Point3> out;
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b) {
                const double s = (a + 0.5) / n, t = (b + 0.5) / n;
                out.push_back((1 - s) * ((1 - t) * p[0] + t * p[3]) + s * ((1 - t) * p[1] + t * p[2]));
            }
        return out;
    };
    std::size_t through = 0, segments = 0;
    for (const Point3 &x : grid(g.polygon(wall), 24))
        for (const Point3 &y : grid(g.polygon(floor_patch), 24)) {
            double lo = 0, hi = 1;
            for (const formfactor::Plane &h : planes) {
                const double sx = h.side(x), sy = h.side(y);  // side along the segment: sx + t (sy − sx) < 0
                if (sx == sy) {
                    if (sx >= 0) hi = -1;
                } else if (sy < sx) lo = std::max(lo, sx / (sx - sy));
                else hi = std::min(hi, sx / (sx - sy));
            }
            through += hi - lo > 1e-6, ++segments;
        }
    REQUIRE(through == segments);
    // The umbrae of the block from the wall patch's corners cover the floor patch, and adaptive
    // takes the pair as hidden whole (F = 0 exactly) without a rule.
    formfactor::Receiver receiver(g.polygon(floor_patch), mesh.patches[floor_patch].normal, formfactor::plane_of(mesh.patches[wall]));
    REQUIRE_FALSE(receiver.lit_part(g.polygon(wall), block, g));
    formfactor::PairDebug debug;
    const formfactor::SymmetricEstimate F =
        formfactor::adaptive_pair(mesh, g, wall, floor_patch, formfactor::Options{.method = Method::adaptive, .tolerance = 1e-5}, &debug);
    REQUIRE(F.ij.value == 0);
    REQUIRE(F.ij.std_error == 0);
    REQUIRE(debug.umbra);
    // A patch lying in one of the block's planes and facing out of it (a lid on its top) is no
    // part of the block's shadow: seen from above, the block hides none of it.
    const Point3 lid[4] = {Point3(150, 165, 100), Point3(150, 165, 150), Point3(200, 165, 150), Point3(200, 165, 100)};
    const Point3 above[4] = {Point3(100, 400, 80), Point3(250, 400, 80), Point3(250, 400, 200), Point3(100, 400, 200)};
    formfactor::Receiver on_top(lid, Normal3(0, 1, 0), formfactor::Plane{Vector3(0, -1, 0), -400});
    REQUIRE(on_top.lit_part(above, block, g));
}

TEST_CASE("adaptive: 1e-5 relative on every closed-form case, obstructed included", "[formfactor][adaptive]") {
    for (const test::ClosedFormCase &c : test::closed_form_cases())
        for (double h : {0.5, 0.34}) {
            const Run r = run_method(load_scene(c.scene), Method::adaptive, h, 1e-5);
            const int G = surface_index(r.S, c.from), H = surface_index(r.S, c.to);
            const double F = r.S.F(G, H), E = r.S.E(G, H);
            INFO(c.scene << " " << c.from << "→" << c.to << " at h = " << h << ": " << F << " (error estimate " << E << "), exact "
                         << c.exact << ", relative error " << (F - c.exact) / c.exact);
            REQUIRE(std::abs(F - c.exact) < 1e-5 * c.exact);
            // The reciprocal entry is the same integral: reciprocity holds to rounding.
            REQUIRE(r.S.areas[H] * r.S.F(H, G) == Approx(r.S.areas[G] * F).epsilon(1e-14));
        }
}

TEST_CASE("adaptive: an obstruction is exactly as large as what it hides", "[formfactor][adaptive]") {
    const double open = analytic::parallel_rectangles(1, 1, 1);
    // A unit square midway: every segment crosses z = ½ at (x + y)/2, inside it, so F = 0 exactly.
    REQUIRE(run_method(squares_with(0, 1, 0, 1, 0.5), Method::adaptive, 0.5, 1e-5).S.F(0, 1) == 0.0);
    // Also when it sits anywhere between the squares.
    REQUIRE(run_method(squares_with(0, 1, 0, 1, 0.2), Method::adaptive, 0.5, 1e-5).S.F(0, 1) == 0.0);
    // Half of the midplane, [0, ½] × [0, 1]: the squares' mirror symmetry x ↦ 1 − x makes it hide
    // exactly half of F.
    const Run half = run_method(squares_with(0, 0.5, 0, 1, 0.5), Method::adaptive, 0.5, 1e-5);
    INFO("half: " << half.S.F(0, 1) << ", exact " << open / 2);
    REQUIRE(std::abs(half.S.F(0, 1) - open / 2) < 1e-5 * open / 2);
    // Outside the shaft (the convex hull of the squares), though inside their bounding box's
    // reach: nothing is hidden, and the entry is the unobstructed one bit for bit.
    const Run beside = run_method(squares_with(1.01, 1.5, 0, 1, 0.5), Method::adaptive, 0.5, 1e-5);
    const Run none = run_method(load_scene("parallel_squares"), Method::adaptive, 0.5, 1e-5);
    REQUIRE(beside.S.F(0, 1) == none.S.F(0, 1));
}

TEST_CASE("adaptive: a cube inside a room: F(cube → room) = 1, F(room → cube) = A_cube / A_room", "[formfactor][adaptive]") {
    // The cube is convex, so all its energy reaches the room; reciprocity then fixes the other
    // entry. The cube hides parts of the room from the room (obstructed pairs) and every row of
    // the closed enclosure sums to 1.
    const Run r = run_method(room_with_cube(), Method::adaptive, 1.0, 1e-5);
    const int room = surface_index(r.S, "room"), cube = surface_index(r.S, "cube");
    const double A_room = 2 * (4 * 3 + 4 * 5 + 3 * 5), A_cube = 6;
    INFO("F(cube→room) " << r.S.F(cube, room) << ", F(room→cube) " << r.S.F(room, cube) << ", exact " << A_cube / A_room);
    REQUIRE(r.S.F(cube, room) == Approx(1.0).epsilon(1e-5));
    REQUIRE(r.S.F(room, cube) == Approx(A_cube / A_room).epsilon(1e-5));
    REQUIRE(r.S.F(room, room) == Approx(1 - A_cube / A_room).epsilon(1e-5));
    const formfactor::Diagnostics d = formfactor::diagnose(r.F, r.mesh);
    INFO("row sums " << d.row_sum_min << " … " << d.row_sum_max);
    REQUIRE(std::abs(d.row_sum_min - 1) < 1e-4);
    REQUIRE(std::abs(d.row_sum_max - 1) < 1e-4);
    REQUIRE(d.reciprocity_max < 1e-13);
}

TEST_CASE("adaptive: agrees with the rays estimator on an obstructed room within 5σ", "[formfactor][adaptive]") {
    const Scene scene = room_with_cubes();
    const Run exact = run_method(scene, Method::adaptive, 1.5, 1e-4);
    const Run rays = run_method(scene, Method::rays, 1.5, 0, 65536);
    int compared = 0;
    double worst = 0;
    for (Eigen::Index g = 0; g < exact.S.F.rows(); ++g)
        for (Eigen::Index h = 0; h < exact.S.F.cols(); ++h) {
            const double sigma = std::hypot(rays.S.E(g, h), exact.S.E(g, h));
            if (sigma == 0) {
                REQUIRE(exact.S.F(g, h) == rays.S.F(g, h));  // both exactly 0: the pair cannot see each other
                continue;
            }
            worst = std::max(worst, std::abs(exact.S.F(g, h) - rays.S.F(g, h)) / sigma);
            ++compared;
        }
    INFO(compared << " surface pairs, worst |difference| / σ = " << worst);
    REQUIRE(compared >= 90);
    REQUIRE(worst < 5);
    const formfactor::Diagnostics d = formfactor::diagnose(exact.F, exact.mesh);
    REQUIRE(std::abs(d.row_sum_min - 1) < 1e-3);
    REQUIRE(std::abs(d.row_sum_max - 1) < 1e-3);
}

TEST_CASE("adaptive: no random numbers: the same bits for any seed and thread count, dense equals sparse", "[formfactor][adaptive]") {
    const Scene scene = room_with_cubes();
    const Run one = run_method(scene, Method::adaptive, 2.0, 1e-3, 0, 1, formfactor::Storage::dense);
    const Run two = run_method(scene, Method::adaptive, 2.0, 1e-3, 0, 2, formfactor::Storage::dense);
    const Run sparse = run_method(scene, Method::adaptive, 2.0, 1e-3, 0, 2, formfactor::Storage::sparse);
    REQUIRE(one.F.dense_F_ == two.F.dense_F_);
    REQUIRE(one.F.dense_E_ == two.F.dense_E_);
    REQUIRE(Eigen::MatrixXd(sparse.F.sparse_F_) == Eigen::MatrixXd(one.F.dense_F_));
    REQUIRE(Eigen::MatrixXd(sparse.F.sparse_E_) == Eigen::MatrixXd(one.F.dense_E_));
    // One pair replayed alone (either direction) equals its entries.
    const auto quads = one.mesh.index_quads();
    const RayScene rays(one.mesh.vertices, quads);
    formfactor::Options o;
    o.method = Method::adaptive;
    o.tolerance = 1e-3;
    for (auto [i, j] : {std::pair{3u, 40u}, std::pair{40u, 3u}, std::pair{0u, 60u}}) {
        const formfactor::Estimate e = formfactor::estimate_pair(one.mesh, i, j, rays, o);
        REQUIRE(e.value == one.F.value(i, j));
        REQUIRE(e.std_error == one.F.std_error(i, j));
    }
}

TEST_CASE("shaft: every polygon a segment between the two patches hits is reported, and the BVH finds the same as brute force",
          "[formfactor][adaptive]") {
    Rng rng(11, 0);
    // Random triangles and parallelograms in a box; A and B two of them.
    const RandomPolygons polygons(rng, 300, 0.4);
    const auto &[corners, count] = polygons;
    const formfactor::PolygonBvh bvh(corners, count);
    auto polygon = [&](std::uint32_t k) { return std::span<const Point3>(corners[k].data(), static_cast<std::size_t>(count[k])); };
    auto uniform_point = [&](std::uint32_t k) {
        double u = rng.uniform(), v = rng.uniform();
        if (count[k] == 3 && u + v > 1) u = 1 - u, v = 1 - v;
        return corners[k][0] + u * (corners[k][1] - corners[k][0]) + v * ((count[k] == 3 ? corners[k][2] : corners[k][3]) - corners[k][0]);
    };
    int hits = 0;
    for (std::uint32_t a = 0; a < 40; ++a) {
        const std::uint32_t b = 299 - a;
        formfactor::Shaft shaft;
        REQUIRE(shaft.build(polygon(a), polygon(b)));
        std::vector<std::uint32_t> found, brute;
        bvh.collect(shaft, a, b, found);
        for (std::uint32_t k = 0; k < corners.size(); ++k)
            if (k != a && k != b && shaft.reaches(polygon(k))) brute.push_back(k);
        REQUIRE(found == brute);
        // Segments between random points of A and B: any polygon one crosses must be in the list.
        for (int s = 0; s < 200; ++s) {
            const Point3 x = uniform_point(a), y = uniform_point(b);
            for (std::uint32_t k = 0; k < corners.size(); ++k) {
                if (k == a || k == b) continue;
                const auto p = polygon(k);
                // Segment–polygon intersection by the fan of triangles (Möller–Trumbore).
                bool hit = false;
                for (std::size_t t = 1; t + 1 < p.size() && !hit; ++t) {
                    const Vector3 d = y - x, e1 = p[t] - p[0], e2 = p[t + 1] - p[0], q = glm::cross(d, e2);
                    const double det = glm::dot(e1, q);
                    if (std::abs(det) < 1e-14) continue;
                    const Vector3 r = x - p[0];
                    const double u = glm::dot(r, q) / det, v = glm::dot(d, glm::cross(r, e1)) / det, t_hit = glm::dot(e2, glm::cross(r, e1)) / det;
                    hit = u > 0 && v > 0 && u + v < 1 && t_hit > 0 && t_hit < 1;
                }
                if (!hit) continue;
                ++hits;
                INFO("segment " << s << " from polygon " << a << " to " << b << " crosses polygon " << k);
                REQUIRE(std::binary_search(found.begin(), found.end(), k));
            }
        }
    }
    REQUIRE(hits > 100);  // the check above had something to check
}

TEST_CASE("shaft: the convex hull of points within rounding of a line writes at most n + 1 corners", "[formfactor][adaptive]") {
    // Points on a line up to rounding, as a solid's patches' corners projected onto a plane come
    // out. The lower chain's turn test and the upper chain's, rounded differently, both kept the
    // middle point of the first set, and the hull wrote n + 2 corners where its callers make room
    // for n + 1 (ASan: a heap overflow in the office room). Found by a search over random sets.
    const std::vector<std::vector<Point2>> sets{
        {{0.34838917348292148, 0.29228376720507143}, {0.23887493732864895, 0.17323461777354679}, {0.52381364116643703, 0.48298165636151924}},
        {{0.063451799885759719, 0.05550628175934548}, {0.012906825815950148, 0.11076810041317044}, {0.36179415864034059, -0.27067731274560558},
         {0.015753510082029104, 0.10765576426953168}}};
    for (std::vector<Point2> points : sets) {
        const int n = static_cast<int>(points.size());
        std::vector<Point2> hull(static_cast<std::size_t>(2 * n + 2), Point2(-7.0));
        const int m = formfactor::convex_hull(points.data(), n, hull.data());
        INFO(n << " points, " << m << " corners");
        REQUIRE(m <= n);
        REQUIRE(std::all_of(hull.begin() + n + 1, hull.end(), [](const Point2 &p) { return p.x == -7.0; }));  // nothing written beyond n + 1
    }
}

TEST_CASE("bvh: reaches_beyond agrees with a scan of every corner, also for planes through the extreme corner",
          "[formfactor][adaptive]") {
    Rng rng(12, 0);
    const RandomPolygons polygons(rng, 500, 0.3);
    const auto &[corners, count] = polygons;
    const formfactor::PolygonBvh bvh(corners, count);
    int beyond = 0, not_beyond = 0;
    for (int t = 0; t < 400; ++t) {
        const Vector3 n = glm::normalize(Vector3(RandomPolygons::random_point(rng, 1)));
        // Through a random corner, through the corner farthest along n, and just inside it.
        double far = -std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < corners.size(); ++k)
            for (int c = 0; c < count[k]; ++c) far = std::max(far, glm::dot(n, corners[k][c]));
        const auto k0 = static_cast<std::size_t>(rng.uniform() * static_cast<double>(corners.size()));
        for (const double d : {glm::dot(n, corners[k0][0]), far, far - 1e-9, far + 1e-9}) {
            const formfactor::Plane h{n, d};
            for (const double offset : {0.0, 1e-9, -1e-9}) {
                bool brute = false;
                for (std::size_t k = 0; k < corners.size(); ++k)
                    for (int c = 0; c < count[k]; ++c) brute |= h.side(corners[k][c]) > offset;
                INFO("plane " << t << ", d " << d << ", offset " << offset);
                REQUIRE(bvh.reaches_beyond(h, offset) == brute);
                (brute ? beyond : not_beyond)++;
            }
        }
    }
    REQUIRE(beyond > 1000);  // both answers were checked many times
    REQUIRE(not_beyond > 1000);
}
