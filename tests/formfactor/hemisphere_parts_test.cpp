// The `hemisphere` estimator's parts alone (formfactor/hemisphere/), against closed forms and
// hand-checked configurations: projected polygons and their cuts, the visibility tree with a
// depth oracle of its own, the entries' geometry, the redistribution of corrections, and the
// worst-first refinement loop that `adaptive` shares.
#include "core/rng.h"
#include "formfactor/hemisphere/bsp.h"
#include "formfactor/hemisphere/entry_geometry.h"
#include "formfactor/hemisphere/polygon2.h"
#include "formfactor/hemisphere/redistribution.h"
#include "formfactor/refinement.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

using namespace lambert;
using namespace lambert::formfactor::hemisphere;
using formfactor::Plane;
using formfactor::Polygon3;
using formfactor::Region;

namespace {

Polygon2 rectangle(double x0, double y0, double x1, double y1) {
    Polygon2 p;
    p.push({x0, y0}, 0), p.push({x1, y0}, 1), p.push({x1, y1}, 2), p.push({x0, y1}, 3);
    return p;
}

std::vector<Line> lines_of(const Polygon2 &p) {
    std::vector<Line> out;
    for (int k = 0; k < p.n; ++k) out.push_back(line_through(p.v[k], p.v[(k + 1) % p.n]));
    return out;
}

/// The point-to-rectangle factor, the rectangle (a × b) parallel to the point's plane at unit
/// height with a corner above the point (Howell's catalogue, B-3).
double corner_rectangle(double a, double b) {
    const double A = std::sqrt(1 + a * a), B = std::sqrt(1 + b * b);
    return (a / A * std::atan(b / A) + b / B * std::atan(a / B)) / (2 * std::numbers::pi);
}

/// Sources at constant heights: label k's polygon lies at height heights[k].
struct FlatDepth {
    std::vector<double> heights;
    double depth(int label, const Point2 &) const { return heights[label]; }
    double lowest(int label, const Polygon2 &, const Box &) const { return heights[label]; }
};

double labelled_area(const VisibilityBsp &tree, int label) {
    double area = 0;
    for (const VisibilityBsp::Node &node : tree.nodes()) {
        if (!node.leaf() || node.label != label) continue;
        Polygon2 cell;
        for (const Point2 &p : tree.cell(node)) cell.push(p, -1);
        area += signed_area(cell);
    }
    return area;
}

}  // namespace

TEST_CASE("hemisphere parts: a convex polygon split by a line keeps its area, tags and orientation", "[formfactor][hemisphere]") {
    const Polygon2 square = rectangle(0, 0, 2, 1);
    REQUIRE(signed_area(square) == Approx(2));
    Polygon2 front, back;
    Cut cut;
    const Line diagonal = line_through({0, 0}, {2, 1});  // inside: above it, on its left
    REQUIRE(split(square, tolerance(square), diagonal, 7, front, back, &cut) == 0);
    REQUIRE(signed_area(front) == Approx(1));
    REQUIRE(signed_area(back) == Approx(1));
    REQUIRE(front.n == 3);
    REQUIRE(back.n == 3);
    for (int k = 0; k < front.n; ++k) REQUIRE(diagonal.side(front.v[k]) >= -1e-15);
    for (int k = 0; k < back.n; ++k) REQUIRE(diagonal.side(back.v[k]) <= 1e-15);
    // The new edge along the line carries the line's tag; the others keep the square's.
    int along = 0;
    for (int k = 0; k < front.n; ++k) along += front.tag[k] == 7;
    REQUIRE(along == 1);
    // A line that misses the polygon leaves it whole, on its side.
    REQUIRE(split(square, tolerance(square), line_through({0, 3}, {1, 3}), 7, front, back) == -1);
    REQUIRE(split(square, tolerance(square), line_through({1, 3}, {0, 3}), 7, front, back) == 1);
    // The cut's far corners decide what is surely no sliver.
    REQUIRE(surely_solid(cut, cut.front, VisibilityBsp::measure(square).box));
    REQUIRE(inside(square, {1, 0.5}));
    REQUIRE_FALSE(inside(square, {1, 1.5}));
}

TEST_CASE("hemisphere parts: rounding's slivers are told from thin polygons", "[formfactor][hemisphere]") {
    REQUIRE(sliver(rectangle(0, 0, 1, 1e-14)));
    REQUIRE_FALSE(sliver(rectangle(0, 0, 1, 1e-9)));
    // Measured relative to the distance from the origin: the same strip far out is a sliver.
    REQUIRE(sliver(rectangle(1e6, 0, 1e6 + 1, 1e-7)));
    REQUIRE_FALSE(sliver(rectangle(0, 0, 1, 1e-7)));
}

TEST_CASE("hemisphere parts: the contour integral at unit height is the point-to-rectangle closed form", "[formfactor][hemisphere]") {
    for (const auto &[a, b] : {std::pair{1.0, 1.0}, std::pair{0.3, 2.5}, std::pair{10.0, 0.1}}) {
        const Polygon2 r = rectangle(0, 0, a, b);
        INFO(a << " × " << b);
        REQUIRE(contour(r.v.data(), r.n) == Approx(corner_rectangle(a, b)).epsilon(1e-13));
    }
    // The whole plane is the whole hemisphere: a huge square centred under the point sees 1.
    const Polygon2 huge = rectangle(-1e7, -1e7, 1e7, 1e7);
    REQUIRE(contour(huge.v.data(), huge.n) == Approx(1).epsilon(1e-12));
}

TEST_CASE("hemisphere parts: the visibility tree keeps the nearest label and its invariants", "[formfactor][hemisphere]") {
    // Two overlapping squares inserted nearest first (label 0 at height 1, label 1 at height 2),
    // then a third nearer than both that covers part of each: each leaf holds the nearest.
    const FlatDepth depth{{1.0, 2.0, 0.5}};
    VisibilityBsp tree(3);
    tree.clear();
    const Polygon2 a = rectangle(0, 0, 2, 2), b = rectangle(1, 1, 3, 3), c = rectangle(1.5, -1, 2.5, 4);
    std::vector<Line> la = lines_of(a), lb = lines_of(b), lc = lines_of(c);
    tree.insert(0, a, la, depth);
    tree.check();
    tree.insert(1, b, lb, depth);
    tree.check();
    REQUIRE(tree.intact(0));
    REQUIRE_FALSE(tree.intact(1));  // part of it lies behind a
    REQUIRE(labelled_area(tree, 0) == Approx(4));
    REQUIRE(labelled_area(tree, 1) == Approx(3));  // 4 less the unit square [1, 2]² behind a
    // Nearer than both, but inserted last (the tree takes any order where the oracle decides).
    tree.insert(2, c, lc, depth);
    tree.check();
    REQUIRE(labelled_area(tree, 2) == Approx(5));
    REQUIRE(labelled_area(tree, 0) == Approx(4 - 1));    // c covers [1.5, 2] × [0, 2] of a
    REQUIRE(labelled_area(tree, 1) == Approx(3 - 1.5));  // and [1.5, 2.5] × [1, 3] of b, less what a hid there
    REQUIRE_FALSE(tree.intact(0));
    REQUIRE(tree.node(tree.leaf_at({0.5, 0.5})).label == 0);
    REQUIRE(tree.node(tree.leaf_at({2.8, 2.8})).label == 1);
    REQUIRE(tree.node(tree.leaf_at({2, 3.5})).label == 2);
    REQUIRE(tree.node(tree.leaf_at({5, 5})).label == -1);
    // What lies behind everything shows only where the leaves hold nothing.
    double behind = 0;
    tree.descend_behind(rectangle(-1, -1, 4, 4), [&](int, const Polygon2 &g) { behind += signed_area(g); });
    REQUIRE(behind == Approx(25 - (3 + 1.5 + 5)).epsilon(1e-12));
}

TEST_CASE("hemisphere parts: a panel standing across a patch gives a chord, a contact and pieces", "[formfactor][hemisphere]") {
    const std::array<Point3, 4> square{Point3(0, 0, 0), Point3(1, 0, 0), Point3(1, 1, 0), Point3(0, 1, 0)};
    const RowPatch i{square, Normal3(0, 0, 1), Plane{Vector3(0, 0, 1), 0}, std::sqrt(2.0), 1e-9};
    // A panel in the plane x = 0.5 facing −x, standing on y ∈ [0.2, 0.6] of the chord.
    const std::array<Point3, 4> panel{Point3(0.5, 0.2, 0), Point3(0.5, 0.2, 1), Point3(0.5, 0.6, 1), Point3(0.5, 0.6, 0)};
    const Plane plane{Vector3(-1, 0, 0), -0.5};
    const std::optional<Chord> c = chord(i, plane);
    REQUIRE(c);
    for (const Point3 &p : *c) REQUIRE(std::abs(p.x - 0.5) < 1e-15);
    REQUIRE(std::abs((*c)[0].y - (*c)[1].y) == Approx(1));
    REQUIRE(stands_on(i, panel, Normal3(-1, 0, 0), plane));
    REQUIRE(kinked(i, plane, {}));
    const std::array<Plane, 1> along{plane};
    REQUIRE_FALSE(kinked(i, plane, along));  // the chord lies on a row cut
    // It touches [0.2, 0.6] of the chord: both ends inside it, so two cuts across.
    const std::optional<Contact> touch = contact(i, panel, plane);
    REQUIRE(touch);
    REQUIRE(touch->cuts.size() == 2);
    REQUIRE(std::min(touch->a.y, touch->b.y) == Approx(0.2));
    REQUIRE(std::max(touch->a.y, touch->b.y) == Approx(0.6));
    // The part of the patch in front of the panel (x < 0.5), cut at y = 0.2 and 0.6: three
    // strips cut across into near squares, half the patch in all.
    const std::vector<Region> front = front_pieces(i, plane, {}, &*touch);
    double fraction = 0;
    for (const Region &r : front) {
        fraction += r.fraction;
        for (const Point3 &p : r.corners.span()) REQUIRE(p.x <= 0.5 + 1e-15);
    }
    REQUIRE(fraction == Approx(0.5).epsilon(1e-14));
    REQUIRE(front.size() >= 3);
    // A panel standing along all of the chord touches it whole: no cuts.
    const std::array<Point3, 4> wall{Point3(0.5, 0, 0), Point3(0.5, 0, 1), Point3(0.5, 1, 1), Point3(0.5, 1, 0)};
    const std::optional<Contact> whole = contact(i, wall, plane);
    REQUIRE(whole);
    REQUIRE(whole->cuts.empty());
    // A plane that misses the patch neither cuts nor touches it.
    const Plane away{Vector3(-1, 0, 0), -2};
    REQUIRE_FALSE(chord(i, away));
    REQUIRE_FALSE(kinked(i, away, {}));
    // The patch cut along both sides of the panel's plane: the pieces tile it.
    double all = 0;
    for (const Region &r : pieces(i, along)) all += r.fraction;
    REQUIRE(all == Approx(1).epsilon(1e-14));
    REQUIRE(segment_polygon_distance(Point3(2, 0, 0), Point3(2, 1, 0), square, Normal3(0, 0, 1)) == Approx(1));
    REQUIRE(segment_polygon_distance(Point3(0.5, -1, 0), Point3(0.5, 2, 0), square, Normal3(0, 0, 1)) == 0);
}

TEST_CASE("hemisphere parts: a slender quad is cut into near squares, in the views' pieces and in a contact's", "[formfactor][hemisphere]") {
    // A strip 0.25 × 0.005 (a 5 mm plate's edge face): 50 : 1. Pieces of aspect 8 or 4.7 (a
    // table leg's side patch) gave entries 25× their estimates: the rules' points lie 4× wider
    // apart along the piece than across it, where the shadows' structure is as fine.
    const std::array<Point3, 4> strip{Point3(0, 0, 0), Point3(0.25, 0, 0), Point3(0.25, 0.005, 0), Point3(0, 0.005, 0)};
    const RowPatch i{strip, Normal3(0, 0, 1), Plane{Vector3(0, 0, 1), 0}, std::hypot(0.25, 0.005), 1e-9};
    auto check = [&](const std::vector<Region> &regions) {
        REQUIRE(regions.size() == 50);
        double fraction = 0;
        for (const Region &r : regions) {
            REQUIRE(r.corners.n == 4);
            const double lu = glm::length(r.corners.v[1] - r.corners.v[0]), lv = glm::length(r.corners.v[3] - r.corners.v[0]);
            REQUIRE(std::max(lu, lv) / std::min(lu, lv) <= 1.01);
            fraction += r.fraction;
        }
        REQUIRE(fraction == Approx(1).epsilon(1e-14));
    };
    check(pieces(i, {}));
    // A panel standing on all of the strip's far edge, facing it.
    const std::array<Point3, 4> panel{Point3(0, 0.005, 0), Point3(0, 0.005, 1), Point3(0.25, 0.005, 1), Point3(0.25, 0.005, 0)};
    const Plane plane{Vector3(0, -1, 0), -0.005};
    const std::optional<Contact> touch = contact(i, panel, plane);
    REQUIRE(touch);
    check(front_pieces(i, plane, {}, &*touch));
}

TEST_CASE("hemisphere parts: a foot rests on the patch where it lies in its plane, faces away and overlaps it", "[formfactor][hemisphere]") {
    const std::array<Point3, 4> square{Point3(0, 0, 0), Point3(1, 0, 0), Point3(1, 1, 0), Point3(0, 1, 0)};
    const RowPatch i{square, Normal3(0, 0, 1), Plane{Vector3(0, 0, 1), 0}, std::sqrt(2.0), 1e-9};
    // A leg's bottom face: counter-clockwise about −z.
    auto foot = [](double x0, double x1, double z) {
        return std::array<Point3, 4>{Point3(x0, x0, z), Point3(x0, x1, z), Point3(x1, x1, z), Point3(x1, x0, z)};
    };
    const Normal3 down(0, 0, -1);
    REQUIRE(rests_on(i, foot(0.25, 0.75, 0), down));
    REQUIRE(rests_on(i, foot(0.9, 1.4, 0), down));          // overlapping a corner
    REQUIRE_FALSE(rests_on(i, foot(0.25, 0.75, 0.1), down));  // above the patch, not on it
    REQUIRE_FALSE(rests_on(i, foot(2, 3, 0), down));          // beside it
    const std::array<Point3, 4> up = foot(0.25, 0.75, 0);
    REQUIRE_FALSE(rests_on(i, std::array<Point3, 4>{up[0], up[3], up[2], up[1]}, Normal3(0, 0, 1)));  // facing the same way
    const std::vector<Plane> sides = foot_sides(foot(0.25, 0.75, 0), down);
    REQUIRE(sides.size() == 4);
    REQUIRE(under(Point3(0.5, 0.5, 0), sides, 1e-12));
    REQUIRE(under(Point3(0.25, 0.5, 0), sides, 1e-12));  // on its edge
    REQUIRE_FALSE(under(Point3(0.1, 0.5, 0), sides, 1e-12));
}

TEST_CASE("hemisphere parts: a convex solid hides a polygon from all of another by their corners", "[formfactor][hemisphere]") {
    // The unit cube between squares in the planes x = -1 (facing +x) and x = 2; the far square
    // small, then as tall as the cube (its top edge and the near square's graze the cube's top:
    // hidden, up to a set of pairs of measure zero), then larger than the cube's shadow.
    const std::vector<Plane> cube{{{1, 0, 0}, 1}, {{-1, 0, 0}, 0}, {{0, 1, 0}, 1}, {{0, -1, 0}, 0}, {{0, 0, 1}, 1}, {{0, 0, -1}, 0}};
    auto square = [](double x, double lo, double hi) {
        return std::vector<Point3>{{x, lo, lo}, {x, hi, lo}, {x, hi, hi}, {x, lo, hi}};
    };
    const double eps = 1e-12;
    const auto near = square(-1, 0.25, 0.75);
    REQUIRE(hides_all(near, square(2, 0.3, 0.7), cube, eps));
    REQUIRE(hides_all(square(-1, 0, 1), square(2, 0, 1), cube, eps));
    // The near square's common shadow on x = 2: from (-1, a, a) the cube's face x = 0 throws
    // [-2a, 3 - 2a], so for a in [0.25, 0.75] it is [-0.5, 1.5] in y and z.
    REQUIRE(hides_all(near, square(2, -0.5, 1.5), cube, eps));
    REQUIRE_FALSE(hides_all(near, square(2, -0.51, 1.5), cube, eps));
    REQUIRE_FALSE(hides_all(near, square(-0.5, 0.25, 0.75), cube, eps));  // in front of the cube
    REQUIRE(meets_solid({-1, 0.5, 0.5}, {2, 0.5, 0.5}, cube, eps));
    REQUIRE(meets_solid({-1, 1, 1}, {2, 1, 1}, cube, eps));  // along an edge: touching counts
    REQUIRE_FALSE(meets_solid({-1, 1.001, 0.5}, {2, 1.001, 0.5}, cube, eps));
    REQUIRE_FALSE(meets_solid({-1, 0.5, 0.5}, {-0.5, 0.5, 0.5}, cube, eps));  // stops short
    // The corners decide: where they say hidden, random segments between the squares meet the
    // cube; where they do not, some corner pair misses it.
    Rng rng(3, 0);
    for (int trial = 0; trial < 200; ++trial) {
        const double lo = -0.7 + rng.uniform(), hi = lo + 0.05 + 2 * rng.uniform();
        const auto far = square(2, lo, hi);
        const bool hidden = hides_all(near, far, cube, eps);
        for (int k = 0; k < 50; ++k) {
            const Point3 a{-1, 0.25 + 0.5 * rng.uniform(), 0.25 + 0.5 * rng.uniform()}, b{2, lo + (hi - lo) * rng.uniform(), lo + (hi - lo) * rng.uniform()};
            if (hidden) REQUIRE(meets_solid(a, b, cube, eps));
        }
        REQUIRE(hidden == (lo >= -0.5 && hi <= 1.5));
    }
}

TEST_CASE("hemisphere parts: redistribution keeps the row's sum and takes no entry below zero", "[formfactor][hemisphere]") {
    const std::vector<std::pair<double, double>> entries{{0.3, 1e-3}, {0.2, 4e-3}, {1e-4, 5e-3}, {0.4999, 0}};
    auto total_share = [&](const Redistribution &r) {
        double s = 0;
        for (const auto &[F, E] : entries) s += r.share(F, E);
        return s;
    };
    SECTION("a small correction goes by the error estimates, capped at the values") {
        const Redistribution r = redistribute(2e-3, entries);
        REQUIRE(total_share(r) == Approx(2e-3).epsilon(1e-12));
        REQUIRE(r.share(0.4999, 0) == Approx(0).margin(1e-15));  // no estimate: takes nothing while the others can
        for (const auto &[F, E] : entries) REQUIRE(F - r.share(F, E) >= 0);
        // In proportion to min(E, F): entry 2 (value 1e-4) takes at most its value's share.
        REQUIRE(r.share(0.2, 4e-3) / r.share(0.3, 1e-3) == Approx(4));
    }
    SECTION("more than the estimates hold goes by the values") {
        const Redistribution r = redistribute(0.1, entries);
        REQUIRE(total_share(r) == Approx(0.1).epsilon(1e-12));
        for (const auto &[F, E] : entries) REQUIRE(F - r.share(F, E) >= 0);
        REQUIRE(r.share(0.4999, 0) > 0);
    }
    SECTION("more than the values: every entry goes to zero") {
        const Redistribution r = redistribute(5, entries);
        for (const auto &[F, E] : entries) REQUIRE(F - r.share(F, E) == Approx(0).margin(1e-15));
    }
    SECTION("a negative correction is given, by the estimates") {
        const Redistribution r = redistribute(-2e-3, entries);
        REQUIRE(total_share(r) == Approx(-2e-3).epsilon(1e-12));
        REQUIRE(r.share(0.2, 4e-3) / r.share(0.3, 1e-3) == Approx(4));
        REQUIRE(r.share(0.4999, 0) == Approx(0).margin(1e-15));
    }
    SECTION("nothing to go back") {
        const Redistribution r = redistribute(0, entries);
        for (const auto &[F, E] : entries) REQUIRE(r.share(F, E) == 0);
    }
}

TEST_CASE("refinement: worst first, the earliest of equal errors, until the rule says stop", "[formfactor][hemisphere][adaptive]") {
    // ∫₀¹ √x dx = 2/3 by midpoint rules on intervals: the error estimate is |fine − coarse|,
    // largest at the singular end, so the splits crowd there.
    struct Cell {
        double a, b, fine, error;
    };
    auto midpoint = [](double a, double b) { return (b - a) * std::sqrt(0.5 * (a + b)); };
    auto make = [&](double a, double b) {
        const double m = 0.5 * (a + b), fine = midpoint(a, m) + midpoint(m, b);
        return Cell{a, b, fine, std::abs(fine - midpoint(a, b))};
    };
    std::vector<Cell> cells{make(0, 0.5), make(0.5, 1)};
    formfactor::RefinementTotals total;
    for (const Cell &c : cells) total.value += c.fine, total.error += c.error, ++total.regions;
    const std::vector<std::size_t> leaves = formfactor::refine_worst_first(
        cells, total, [](const formfactor::RefinementTotals &t) { return t.error > 1e-6 && t.regions < 5000; },
        [&](std::size_t worst, std::vector<Cell> &out) {
            const Cell c = out[worst];
            out.push_back(make(c.a, 0.5 * (c.a + c.b)));
            out.push_back(make(0.5 * (c.a + c.b), c.b));
        });
    double value = 0, error = 0, length = 0;
    for (std::size_t k : leaves) value += cells[k].fine, error += cells[k].error, length += cells[k].b - cells[k].a;
    REQUIRE(std::is_sorted(leaves.begin(), leaves.end()));
    REQUIRE(static_cast<int>(leaves.size()) == total.regions);
    REQUIRE(length == Approx(1));
    REQUIRE(value == Approx(total.value).epsilon(1e-12));
    REQUIRE(error <= 1e-6 * (1 + 1e-9));
    REQUIRE(std::abs(value - 2.0 / 3.0) <= error);  // the estimate bounds the error here
    // Equal errors: the earliest goes first.
    std::vector<Cell> ties{{0, 1, 1, 1}, {1, 2, 1, 1}};
    formfactor::RefinementTotals t2{2, 2, 2};
    std::vector<std::size_t> split;
    formfactor::refine_worst_first(ties, t2, [&](const formfactor::RefinementTotals &) { return split.size() < 1; },
                                   [&](std::size_t worst, std::vector<Cell> &out) {
                                       split.push_back(worst);
                                       out.push_back({0, 1, 0, 0});
                                   });
    REQUIRE(split == std::vector<std::size_t>{0});
}

TEST_CASE("hemisphere parts: an occluder edge parallel to the receiver's (or nearly, over a narrow band) kinks the integrand along a chord", "[formfactor][hemisphere]") {
    // Patch i the unit square at z = 0 facing up, the receiver J the unit square at z = 1 facing
    // down, an occluder edge along y at x = 0.4, z = 0.5. From points of patch i on the plane
    // through it and J's edge x = 0, z = 1 (x = 0.4 − 0.8 (z − 0.5): at z = 0, x = 0.8), the edge's
    // shadow lines up with J's edge: one event, along x = 0.8. The plane through it and J's other
    // y edge (x = 1, z = 1) meets z = 0 at x = −0.2, off the patch.
    const std::array<Point3, 4> square{Point3(0, 0, 0), Point3(1, 0, 0), Point3(1, 1, 0), Point3(0, 1, 0)};
    const RowPatch i{square, Normal3(0, 0, 1), Plane{Vector3(0, 0, 1), 0}, std::sqrt(2.0), 1e-9};
    const std::array<Point3, 4> J{Point3(0, 0, 1), Point3(0, 1, 1), Point3(1, 1, 1), Point3(1, 0, 1)};
    const std::vector<Segment> edge{{Point3(0.4, 0, 0.5), Point3(0.4, 1, 0.5)}};
    std::vector<Plane> out;
    std::vector<double> sharp;
    kink_events(i, J, edge, {}, {}, out, &sharp);
    REQUIRE(out.size() == 1);
    REQUIRE(sharp == std::vector<double>{0.0});
    const std::optional<Chord> c = chord(i, out[0]);
    REQUIRE(c);
    for (const Point3 &p : *c) REQUIRE(p.x == Approx(0.8).margin(1e-12));
    // Far along y, the edge's image from the chord (y' = 2y_e − y: y_e ∈ [5, 6]) misses J.
    out.clear();
    kink_events(i, J, std::vector<Segment>{{Point3(0.4, 5, 0.5), Point3(0.4, 6, 0.5)}}, {}, {}, out);
    REQUIRE(out.empty());
    // Nearly parallel to J's edge x = 0 (rising 0.1 in z over its length, a sine of 0.0995):
    // the edge's image sweeps across J's edge between the planes through the edge and J's
    // corners (0, 0, 1) and (0, 1, 1), which meet z = 0 along x = 0.7273 + 0.0727 y and
    // x = 0.8 + 0.0889 y. One event, along the plane through the edge and the middle (0, 0.5, 1)
    // of J's edge (x = 0.76 + 0.08 y), its band as wide as the farthest of its chord's ends from
    // either plane: from (0.84, 1), 0.0489 along x, 0.0487 across the line.
    out.clear();
    std::vector<double> widths;
    kink_events(i, J, std::vector<Segment>{{Point3(0.4, 0, 0.45), Point3(0.4, 1, 0.55)}}, {}, {}, out, &widths);
    REQUIRE(out.size() == 1);
    REQUIRE(widths.size() == 1);
    REQUIRE(widths[0] == Approx(0.0487).margin(1e-4));
    const std::optional<Chord> band = chord(i, out[0]);
    REQUIRE(band);
    for (const Point3 &p : *band) REQUIRE(p.x == Approx(0.76 + 0.08 * p.y).margin(1e-9));
    // Rising 0.5 (a sine of 0.45): not nearly parallel, no event.
    out.clear();
    kink_events(i, J, std::vector<Segment>{{Point3(0.4, 0, 0.25), Point3(0.4, 1, 0.75)}}, {}, {}, out);
    REQUIRE(out.empty());
    // A face seen edge on: a panel in the plane x = 0.3 cuts both patches, one event along its
    // plane, not repeated where the plane is a known cut already.
    const std::array<Point3, 4> panel{Point3(0.3, 0.2, 0.4), Point3(0.3, 0.8, 0.4), Point3(0.3, 0.8, 0.6), Point3(0.3, 0.2, 0.6)};
    const Plane x03{Vector3(1, 0, 0), 0.3};
    const std::vector<Face> faces{{x03, panel}};
    out.clear();
    kink_events(i, J, {}, faces, {}, out);
    REQUIRE(out.size() == 1);
    REQUIRE(std::abs(out[0].side(Point3(0.3, 0.5, 0))) < 1e-15);
    out.clear();
    const std::array<Plane, 1> known{x03};
    kink_events(i, J, {}, faces, known, out);
    REQUIRE(out.empty());
}
