// Every estimator against the closed forms carried by the analytic built-in scenes, meshed into
// several patches and aggregated to surfaces. Tolerances: hybrid 1e-5 relative where nothing
// blocks (its visibility rays then all pass and only quadrature error remains); Monte Carlo
// estimators within 5 standard errors, their own (upper-bound) errors.
#include "core/brute_force_visibility.h"
#include "core/error.h"
#include "formfactor/analytic.h"
#include "formfactor/estimators.h"
#include "formfactor/formfactor.h"
#include "formfactor/quadrature.h"
#include "formfactor_runs.h"
#include "test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <barrier>
#include <numeric>
#include <thread>
#include <unsupported/Eigen/SparseExtra>

#include <fstream>
#include <tuple>

using namespace lambert;
using formfactor::Method;

namespace {

using Run = test::FormFactorRun;
using test::surface_index;

Run run(const std::string &scene_name, Method method, double max_edge, int samples = 0, std::uint64_t seed = 1,
        int threads = 0, formfactor::Storage storage = formfactor::Storage::automatic) {
    formfactor::Options o;
    o.method = method;
    o.samples = samples;
    o.seed = seed;
    o.threads = threads;
    o.storage = storage;
    return test::run_formfactors(load_scene(scene_name), max_edge, o);
}

/// Exact F between two planar polygons by the double contour integral (Stokes; Sparrow 1963):
///   A_1 F_12 = 1/(2π) ∮_{C1} ∮_{C2} ln r  dr_1 · dr_2,
/// each contour counter-clockwise about its own normal, evaluated with 24-point Gauss–Legendre
/// on every pair of edges (smooth unless the contours touch). Independent of the estimators.
double contour_form_factor(const std::vector<Point3> &p1, const std::vector<Point3> &p2) {
    std::vector<double> t, w;
    quadrature::gauss_legendre(24, t, w);
    double sum = 0;
    for (std::size_t a = 0; a < p1.size(); ++a) {
        const Point3 &a0 = p1[a], &a1 = p1[(a + 1) % p1.size()];
        for (std::size_t b = 0; b < p2.size(); ++b) {
            const Point3 &b0 = p2[b], &b1 = p2[(b + 1) % p2.size()];
            const double dot = glm::dot(a1 - a0, b1 - b0);
            if (dot == 0) continue;
            double s = 0;
            for (int i = 0; i < 24; ++i)
                for (int j = 0; j < 24; ++j)
                    s += w[i] * w[j] * std::log(glm::length(a0 + t[i] * (a1 - a0) - b0 - t[j] * (b1 - b0)));
            sum += s * dot;
        }
    }
    return sum / (2 * kPi * glm::length(vector_area(p1)));
}

struct Case {
    const char *scene, *from, *to;
    double exact;
    bool obstructed;
};

std::vector<Case> cases() {
    const Scene disks = load_scene("coaxial_disks");
    return {
        {"parallel_squares", "bottom", "top", analytic::parallel_rectangles(1, 1, 1), false},
        {"parallel_squares_0.5", "bottom", "top", analytic::parallel_rectangles(1, 1, 0.5), false},
        {"parallel_squares_2", "bottom", "top", analytic::parallel_rectangles(1, 1, 2), false},
        {"perpendicular_squares", "floor", "wall", analytic::perpendicular_rectangles(1, 1, 1), false},
        {"coaxial_disks", "bottom", "top",
         contour_form_factor(disks.find_surface("bottom")->faces[0].outer, disks.find_surface("top")->faces[0].outer), false},
        {"obstructed_squares", "bottom", "top", 0.75 * analytic::parallel_rectangles(1, 1, 1), true},
        {"furnace_box", "z0", "z1", analytic::parallel_rectangles(1, 1, 1), false},
        {"furnace_box", "z0", "x0", analytic::perpendicular_rectangles(1, 1, 1), false},
    };
}

}  // namespace

TEST_CASE("formfactor: the contour integral reproduces the closed forms", "[formfactor]") {
    // Validates the independent reference used for the faceted disks.
    const std::vector<Point3> bottom = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    const std::vector<Point3> top = {{0, 0, 1}, {0, 1, 1}, {1, 1, 1}, {1, 0, 1}};
    REQUIRE(contour_form_factor(bottom, top) == Approx(analytic::parallel_rectangles(1, 1, 1)).epsilon(1e-9));
    // The 256-gons have a little less area than the disks; their factor is a little smaller.
    const Scene disks = load_scene("coaxial_disks");
    const double faceted = contour_form_factor(disks.find_surface("bottom")->faces[0].outer, disks.find_surface("top")->faces[0].outer);
    REQUIRE(faceted < analytic::coaxial_disks(1, 1, 1));
    REQUIRE(faceted == Approx(analytic::coaxial_disks(1, 1, 1)).epsilon(2e-4));
}

TEST_CASE("formfactor: hybrid reaches 1e-5 relative where nothing blocks, 5σ where something does", "[formfactor]") {
    for (const Case &c : cases()) {
        for (double h : {0.5, 0.34}) {
            const Run r = run(c.scene, Method::hybrid, h);
            const int G = surface_index(r.S, c.from), H = surface_index(r.S, c.to);
            const double F = r.S.F(G, H), se = r.S.E(G, H);
            INFO(c.scene << " " << c.from << "→" << c.to << " at h = " << h << ": " << F << " ± " << se << ", exact " << c.exact
                         << ", relative error " << (F - c.exact) / c.exact);
            if (c.obstructed) {
                REQUIRE(se > 0);
                REQUIRE(std::abs(F - c.exact) < 5 * se);
            } else {
                REQUIRE(se == 0);  // every shadow ray passed: only quadrature error is left
                REQUIRE(std::abs(F - c.exact) < 1e-5 * c.exact);
            }
        }
    }
}

TEST_CASE("formfactor: pairs and rays are within 5σ, and their errors shrink 4× for 16× the samples", "[formfactor]") {
    for (Method m : {Method::pairs, Method::rays}) {
        for (const Case &c : cases()) {
            // The kernel's 1/r² singularity at a shared edge gives `pairs` infinite variance
            // there: its error bars are not to be trusted, so it is not tested.
            const bool singular = m == Method::pairs && (std::string(c.scene) == "perpendicular_squares" ||
                                                         (std::string(c.scene) == "furnace_box" && std::string(c.to) == "x0"));
            if (singular) continue;
            const int n0 = m == Method::pairs ? 256 : 1024;
            const Run coarse = run(c.scene, m, 0.5, n0, 11), fine = run(c.scene, m, 0.5, 16 * n0, 12);
            const int G = surface_index(coarse.S, c.from), H = surface_index(coarse.S, c.to);
            const double F0 = coarse.S.F(G, H), e0 = coarse.S.E(G, H), F1 = fine.S.F(G, H), e1 = fine.S.E(G, H);
            INFO(formfactor::method_name(m) << " on " << c.scene << " " << c.from << "→" << c.to << ": N " << F0 << " ± " << e0
                                             << ", 16N " << F1 << " ± " << e1 << ", exact " << c.exact);
            REQUIRE(std::abs(F0 - c.exact) < 5 * e0);
            REQUIRE(std::abs(F1 - c.exact) < 5 * e1);
            // The standard error, estimated from thousands of samples, falls as 1/√N.
            REQUIRE(e0 / e1 > 3.5);
            REQUIRE(e0 / e1 < 4.6);
        }
    }
}

TEST_CASE("formfactor: rays estimates are unbiased on the shared-edge case (RMS error over seeds)", "[formfactor]") {
    // The statistical check of the error itself, not of its estimate: over 16 seeds the RMS
    // error at 16N is a quarter of that at N. With 16 replicates each mean square has a χ²₁₆
    // spread; the ratio of two such is F(16,16), inside [1/3.4, 3.4] with probability 0.99.
    const double exact = analytic::perpendicular_rectangles(1, 1, 1);
    double ms0 = 0, ms1 = 0;
    for (std::uint64_t seed = 0; seed < 16; ++seed) {
        const Run a = run("perpendicular_squares", Method::rays, 0.5, 256, 100 + seed);
        const Run b = run("perpendicular_squares", Method::rays, 0.5, 16 * 256, 200 + seed);
        ms0 += std::pow(a.S.F(0, 1) - exact, 2) / 16;
        ms1 += std::pow(b.S.F(0, 1) - exact, 2) / 16;
    }
    const double ratio = std::sqrt(ms0 / ms1);
    INFO("RMS error ratio " << ratio);
    REQUIRE(ratio > 4 / std::sqrt(3.4));
    REQUIRE(ratio < 4 * std::sqrt(3.4));
}

TEST_CASE("formfactor: closed enclosures sum to one", "[formfactor]") {
    // rays: every ray hits a wall of the closed cube, so every row sums to exactly 1.
    const Run rays = run("furnace_box", Method::rays, 0.34, 256);
    const formfactor::Diagnostics d = formfactor::diagnose(rays.F, rays.mesh);
    REQUIRE(d.row_sum_min == 1.0);
    REQUIRE(d.row_sum_max == 1.0);
    // hybrid: quadrature error only.
    const Run hybrid = run("furnace_box", Method::hybrid, 0.34);
    const formfactor::Diagnostics h = formfactor::diagnose(hybrid.F, hybrid.mesh);
    REQUIRE(h.row_sum_min == Approx(1.0).epsilon(1e-5));
    REQUIRE(h.row_sum_max == Approx(1.0).epsilon(1e-5));
    REQUIRE(h.reciprocity_max < 1e-5);
    for (Eigen::Index g = 0; g < hybrid.S.F.rows(); ++g) REQUIRE(hybrid.S.F.row(g).sum() == Approx(1.0).epsilon(1e-6));
}

TEST_CASE("formfactor: inside a sphere F_ij = A_j / A, up to the faceting", "[formfactor]") {
    const Run r = run("sphere_interior", Method::hybrid, 0.5);
    double total = 0;
    for (std::uint32_t j = 0; j < r.mesh.radiating_patches; ++j) total += r.mesh.patches[j].area;
    // Every patch's row, summed over the patches of the far half of the sphere, against their
    // area share. The facets of a 48 × 24 UV sphere are up to 3.75° off the sphere's tangent
    // planes, which moves a half-sphere's share by a few 1e-3 (measured 2e-3 at most).
    double worst = 0;
    for (std::uint32_t i = 0; i < r.mesh.radiating_patches; i += 7) {
        double F = 0, A = 0;
        const Normal3 n = r.mesh.patches[i].normal;  // points inward
        for (std::uint32_t j = 0; j < r.mesh.radiating_patches; ++j)
            if (glm::dot(r.mesh.patches[j].centroid, n) < 0) {
                F += r.F.value(i, j);
                A += r.mesh.patches[j].area;
            }
        worst = std::max(worst, std::abs(F - A / total) / (A / total));
    }
    INFO("worst relative deviation " << worst);
    REQUIRE(worst < 5e-3);
}

TEST_CASE("formfactor: same seed, same bits, for 1 and 2 threads, dense equals sparse", "[formfactor]") {
    for (Method m : {Method::hybrid, Method::pairs, Method::rays}) {
        INFO(formfactor::method_name(m));
        const Run one = run("cornell", m, 150, 16, 5, 1, formfactor::Storage::dense);
        const Run two = run("cornell", m, 150, 16, 5, 2, formfactor::Storage::dense);
        const Run sparse = run("cornell", m, 150, 16, 5, 2, formfactor::Storage::sparse);
        REQUIRE(one.F.dense_F_ == two.F.dense_F_);
        REQUIRE(one.F.dense_E_ == two.F.dense_E_);
        REQUIRE(Eigen::MatrixXd(sparse.F.sparse_F_) == Eigen::MatrixXd(one.F.dense_F_));
        const Run other_seed = run("cornell", m, 150, 16, 6, 2, formfactor::Storage::dense);
        REQUIRE(!(other_seed.F.dense_F_ == one.F.dense_F_));
    }
}

TEST_CASE("formfactor: one pair replayed alone equals its matrix entry", "[formfactor]") {
    const PatchMesh mesh = mesh_scene(load_scene("cornell"), {.max_edge = 150});
    const auto quads = mesh.index_quads();
    const RayScene scene(mesh.vertices, quads);
    for (Method m : {Method::hybrid, Method::pairs, Method::rays}) {
        formfactor::Options o;
        o.method = m;
        o.seed = 3;
        o.progress = false;
        const formfactor::FormFactors F = formfactor::compute(mesh, scene, o);
        for (auto [i, j] : {std::pair{3u, 40u}, std::pair{40u, 3u}, std::pair{10u, 70u}}) {
            const formfactor::Estimate e = formfactor::estimate_pair(mesh, i, j, scene, o);
            REQUIRE(e.value == F.value(i, j));
            REQUIRE(e.std_error == F.std_error(i, j));
        }
    }
}

TEST_CASE("formfactor: Embree and brute-force visibility give the same matrix", "[formfactor]") {
    for (const char *name : {"obstructed_squares", "cornell"}) {
        const PatchMesh mesh = mesh_scene(load_scene(name), {.max_edge = std::string(name) == "cornell" ? 200.0 : 0.5});
        const auto quads = mesh.index_quads();
        const RayScene embree(mesh.vertices, quads);
        const BruteForceVisibility brute(mesh.vertices, quads);
        for (Method m : {Method::hybrid, Method::pairs, Method::rays}) {
            INFO(name << ", " << formfactor::method_name(m));
            formfactor::Options o;
            o.method = m;
            o.samples = 64;
            o.progress = false;
            o.storage = formfactor::Storage::dense;
            const auto a = formfactor::compute(mesh, embree, o), b = formfactor::compute(mesh, brute, o);
            // float32 and double may disagree on a ray that grazes an edge: allow a handful.
            const double differing = double((a.dense_F_ - b.dense_F_).cwiseAbs().cast<double>().unaryExpr([](double x) { return x > 1e-12 ? 1.0 : 0.0; }).sum());
            REQUIRE(differing <= 0.002 * double(a.size() * a.size()));
            REQUIRE((a.dense_F_ - b.dense_F_).cwiseAbs().maxCoeff() < 0.05);
        }
    }
}

TEST_CASE("formfactor: the relative reciprocity figure is over pairs both sides see, the absolute one over all", "[formfactor]") {
    // Sampled rows see some pairs from one side only (F_ij > 0, F_ji = 0), whose relative figure
    // would be 1 however small the entry: recomputed here pair by pair.
    const Run r = run("furnace_box", Method::rays, 0.34, 16);
    const formfactor::Diagnostics d = formfactor::diagnose(r.F, r.mesh);
    double relative = 0, absolute = 0;
    std::size_t both = 0, one = 0;
    for (std::size_t i = 0; i < r.F.size(); ++i)
        for (std::size_t j = i + 1; j < r.F.size(); ++j) {
            const double a = r.mesh.patches[i].area * r.F.value(i, j), b = r.mesh.patches[j].area * r.F.value(j, i);
            if (a == 0 && b == 0) continue;
            absolute = std::max(absolute, std::abs(a - b) / std::max(r.mesh.patches[i].area, r.mesh.patches[j].area));
            if (a == 0 || b == 0) {
                ++one;
                continue;
            }
            ++both;
            relative = std::max(relative, std::abs(a - b) / std::max(a, b));
        }
    REQUIRE(one > 0);  // 16 rays a patch leave pairs unseen from one side
    REQUIRE(d.pairs_one_sided == one);
    REQUIRE(d.pairs_checked == both);
    REQUIRE(d.reciprocity_max == relative);
    REQUIRE(d.reciprocity_max < 1);
    REQUIRE(d.reciprocity_absolute_max == absolute);
}

TEST_CASE("formfactor: reciprocity averaging and closure scaling", "[formfactor]") {
    Run r = run("furnace_box", Method::rays, 0.34, 256);
    const formfactor::Diagnostics raw = formfactor::diagnose(r.F, r.mesh);
    REQUIRE(raw.reciprocity_max > 0.01);  // raw MC estimates are not reciprocal
    formfactor::FormFactors averaged = r.F;
    formfactor::average_reciprocity(averaged, r.mesh);
    REQUIRE(formfactor::diagnose(averaged, r.mesh).reciprocity_max < 1e-12);
    REQUIRE(formfactor::diagnose(averaged, r.mesh).reciprocity_absolute_max < 1e-15);
    // One entry moved by δ after averaging, between patches of different areas (the Cornell
    // box's): the absolute figure is that pair's A_i δ / max(A_i, A_j), in either direction.
    {
        Run c = run("cornell", Method::rays, 150, 64, 2, 0, formfactor::Storage::dense);
        formfactor::average_reciprocity(c.F, c.mesh);
        std::size_t i = 0, j = 1;
        while (j < c.F.size() && (c.F.value(i, j) == 0 || std::abs(c.mesh.patches[i].area - c.mesh.patches[j].area) < 1e-3)) ++j;
        REQUIRE(j < c.F.size());
        const double Ai = c.mesh.patches[i].area, Aj = c.mesh.patches[j].area, delta = 1e-3;
        for (const auto &[p, q, Ap] : {std::tuple{i, j, Ai}, std::tuple{j, i, Aj}}) {
            formfactor::FormFactors moved = c.F;
            moved.dense_F_(p, q) += delta;
            INFO("pair " << p << " -> " << q << ", areas " << Ai << " and " << Aj);
            REQUIRE(formfactor::diagnose(moved, c.mesh).reciprocity_absolute_max == Approx(Ap * delta / std::max(Ai, Aj)).epsilon(1e-6));
        }
    }
    formfactor::FormFactors closed = r.F;
    formfactor::scale_closure(closed, r.mesh);
    const formfactor::Diagnostics c = formfactor::diagnose(closed, r.mesh);
    REQUIRE(c.reciprocity_max < 1e-12);
    REQUIRE(c.row_sum_min == Approx(1.0).epsilon(1e-10));
    REQUIRE(c.row_sum_max == Approx(1.0).epsilon(1e-10));
    // Sparse storage: entries present on one side only are mirrored first.
    Run s = run("cornell", Method::rays, 150, 64, 2, 0, formfactor::Storage::sparse);
    formfactor::average_reciprocity(s.F, s.mesh);
    REQUIRE(formfactor::diagnose(s.F, s.mesh).reciprocity_max < 1e-12);
}

TEST_CASE("formfactor: the surface matrix takes an enclosure's entries from the others' rows and closure", "[formfactor]") {
    // Which scenes have an enclosure: a room around floating cubes, or cubes resting on its
    // floor (the points under them see their inside: the room's rows sum to its uncovered
    // share), and a sphere's inside do; overlapping boxes on the floor (what they cover would
    // count twice), a free-standing panel (its back is seen), a room whose walls are surfaces of
    // their own, and open squares do not.
    double row_sum = 0;
    auto enclosure = [&](const Scene &scene) {
        const PatchMesh mesh = mesh_scene(scene, {.max_edge = 1.5});
        const formfactor::Enclosure e = formfactor::enclosure_surface(mesh, formfactor::PatchGeometry(mesh));
        row_sum = e.row_sum;
        return e.surface < 0 ? std::string() : mesh.surfaces[static_cast<std::size_t>(e.surface)].name;
    };
    REQUIRE(enclosure(test::room_with_cubes()) == "room");
    REQUIRE(enclosure(load_scene("sphere_interior")) == "sphere");
    auto room_with = [](const std::string &inside) {
        return parse_scene_json(R"({"name": "r", "surfaces": [{"name": "room", "material": {"rho": 0.5, "E": 1}, "type": "box",
            "min": [0,0,0], "max": [4,3,4], "normals": "inward"}, )" + inside + "]}", "r", ".");
    };
    REQUIRE(enclosure(room_with(R"({"name": "cube", "material": {"rho": 0.5}, "type": "box", "min": [1,1,1], "max": [2,2,2]})")) == "room");
    REQUIRE(row_sum == 1.0);
    // Resting on the floor and against a wall: 1 + 0.5 of the room's 80 covered.
    REQUIRE(enclosure(room_with(R"({"name": "cube", "material": {"rho": 0.5}, "type": "box", "min": [1,0,1], "max": [2,1,2]},
        {"name": "shelf", "material": {"rho": 0.5}, "type": "box", "min": [3,1,0], "max": [3.5,2,1]})")) == "room");
    REQUIRE(std::abs(row_sum - (1 - 1.5 / 80)) < 1e-8);
    REQUIRE(enclosure(room_with(R"({"name": "a", "material": {"rho": 0.5}, "type": "box", "min": [1,0,1], "max": [2,1,2]},
        {"name": "b", "material": {"rho": 0.5}, "type": "box", "min": [1.5,0,1.5], "max": [2.5,1,2.5]})")).empty());
    REQUIRE(enclosure(room_with(R"({"name": "panel", "material": {"rho": 0.5}, "type": "rectangle", "corner": [1,1,1],
        "edge1": [1,0,0], "edge2": [0,1,0]})")).empty());
    // Solids of any orientation: apart from the walls by one of their planes or a wall's own
    // (a tilted box's faces do not hold the whole floor on one side).
    REQUIRE(enclosure(test::room_with_turned_solids(0.05)) == "room");
    REQUIRE(row_sum == 1.0);
    // Two of them stand on the floor: what they cover is their feet (the patches facing down at
    // the floor's height), whose areas the mesh gives apart from the floor's.
    REQUIRE(enclosure(test::room_with_turned_solids()) == "room");
    {
        const PatchMesh turned = mesh_scene(test::room_with_turned_solids(), {.max_edge = 1.5});
        double feet = 0;
        for (std::size_t k = turned.surfaces[0].patch_count; k < turned.patches.size(); ++k)
            if (turned.patches[k].normal.y < -0.999999 && std::abs(turned.patches[k].centroid.y) < 1e-9) feet += turned.patches[k].area;
        REQUIRE(feet > 1.9);  // the prism's triangle (1.225) and the box's 1.2 × 0.6
        REQUIRE(std::abs(row_sum - (1 - feet / turned.surfaces[0].area)) < 1e-9);
    }
    REQUIRE(enclosure(load_scene("furnace_box")).empty());
    REQUIRE(enclosure(load_scene("parallel_squares")).empty());

    // The room's entries by reciprocity and its own by closure, against the same method with
    // the room's rows computed: within the two error estimates (hemisphere) or 5 combined
    // standard errors (rays, whose rows are independent).
    const Scene scene = test::room_with_cubes();
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 1.5});
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    for (const auto &[method, parameter] : {std::pair{Method::hemisphere, 1e-4}, std::pair{Method::rays, 4096.0}}) {
        formfactor::Options o;
        o.method = method;
        o.progress = false;
        if (method == Method::rays) o.samples = static_cast<int>(parameter), o.seed = 3;
        else o.tolerance = parameter;
        const formfactor::SurfaceRun fast = formfactor::compute_surfaces(mesh, rays, o);
        const formfactor::SurfaceRun every = formfactor::compute_surfaces(mesh, rays, o, true);
        REQUIRE(fast.enclosure == 0);
        REQUIRE(every.enclosure == -1);
        const formfactor::FormFactors full = formfactor::compute(mesh, rays, o);
        const formfactor::SurfaceMatrix S = formfactor::aggregate_surfaces(full, mesh);
        REQUIRE(every.S.F == S.F);
        REQUIRE(every.S.E == S.E);
        const PatchSurface &room = mesh.surfaces[0];
        for (std::uint32_t k = room.first_patch; k < room.first_patch + room.patch_count; ++k) {
            std::size_t entries = 0;
            fast.F.for_each_in_row(k, [&](std::size_t, double, double) { ++entries; });
            REQUIRE(entries == 0);  // not computed
        }
        const bool estimates = method == Method::hemisphere;
        int compared = 0;
        for (Eigen::Index h = 0; h < S.F.cols(); ++h) {
            INFO(formfactor::method_name(method) << ": room -> " << S.names[static_cast<std::size_t>(h)] << ": " << fast.S.F(0, h) << " ± "
                                                 << fast.S.E(0, h) << " against " << S.F(0, h) << " ± " << S.E(0, h));
            const double limit = estimates ? fast.S.E(0, h) + S.E(0, h) + 1e-12 : 5 * std::hypot(fast.S.E(0, h), S.E(0, h));
            REQUIRE(std::abs(fast.S.F(0, h) - S.F(0, h)) <= limit);
            REQUIRE(fast.S.F(0, h) > 0);
            compared += S.F(0, h) > 0;
        }
        REQUIRE(compared == S.F.cols());  // the room sees itself and every cube face
        REQUIRE(fast.S.F.row(0).sum() == Approx(1.0).epsilon(1e-12));
        // The other rows are as computed.
        REQUIRE(fast.S.F.bottomRows(S.F.rows() - 1) == S.F.bottomRows(S.F.rows() - 1));
    }
    // Where most of what a solid's face sees can block (16 cubes in a room of 16 patches; the
    // turned solids floating in a room of 6), its rows give the room's patches as one entry, the
    // rest of what each point sees; where two of them rest on the floor (their feet cannot
    // block) they do not, and the room's own entry is its uncovered share less the others. The
    // surface matrix against the one from every row (within both estimates), and against
    // adaptive's (an independent estimator: shafts and polygon clipping per pair; the room's
    // entries within the estimates, every entry within the tolerance). The same bits on one
    // thread.
    std::ostringstream text;
    text << R"({"name": "cubes", "surfaces": [{"name": "room", "material": {"rho": 0.5, "E": 1}, "type": "box", "min": [0,0,0], "max": [6,3,6], "normals": "inward"})";
    for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
            const double x = 0.6 + 1.4 * a, z = 0.7 + 1.4 * b, y = 0.8 + 0.3 * ((a * 3 + b) % 4);
            text << R"(, {"name": "c)" << a << b << R"(", "material": {"rho": 0.5}, "type": "box", "min": [)" << x << "," << y << "," << z
                 << "], \"max\": [" << x + 0.5 << "," << y + 0.5 << "," << z + 0.5 << "]}";
        }
    text << "]}";
    for (const auto &[scene_lumped, max_edge, lumps] : {std::tuple{parse_scene_json(text.str(), "cubes", "."), 3.0, true},
                                                        std::tuple{test::room_with_turned_solids(0.05), 6.0, true},
                                                        std::tuple{test::room_with_turned_solids(), 6.0, false}}) {
        const PatchMesh cubes = mesh_scene(scene_lumped, {.max_edge = max_edge});
        const RayScene cube_rays(cubes.vertices, cubes.index_quads());
        formfactor::Options o;
        o.method = Method::hemisphere;
        o.tolerance = 1e-4;
        o.progress = false;
        const formfactor::SurfaceRun lumped = formfactor::compute_surfaces(cubes, cube_rays, o);
        const formfactor::SurfaceRun every = formfactor::compute_surfaces(cubes, cube_rays, o, true);
        o.threads = 1;
        const formfactor::SurfaceRun one = formfactor::compute_surfaces(cubes, cube_rays, o);
        REQUIRE(one.S.F == lumped.S.F);
        REQUIRE(one.S.E == lumped.S.E);
        o.threads = 0;
        o.method = Method::adaptive;
        o.tolerance = 1e-5;
        const formfactor::SurfaceRun reference = formfactor::compute_surfaces(cubes, cube_rays, o);
        REQUIRE(lumped.enclosure == 0);
        const PatchSurface &room = cubes.surfaces[0];
        int lumped_rows = 0;
        for (std::size_t i = room.patch_count; i < cubes.radiating_patches; ++i) {
            int room_entries = 0;
            lumped.F.for_each_in_row(i, [&](std::size_t j, double, double) { room_entries += j < room.patch_count; });
            lumped_rows += room_entries == 1;
        }
        INFO(scene_lumped.name << ": " << lumped_rows << " of " << cubes.radiating_patches - room.patch_count << " rows lumped");
        if (lumps) REQUIRE(2 * lumped_rows > static_cast<int>(cubes.radiating_patches - room.patch_count));
        else REQUIRE(lumped_rows == 0);
        for (Eigen::Index g = 0; g < lumped.S.F.rows(); ++g)
            for (Eigen::Index h = 0; h < lumped.S.F.cols(); ++h) {
                const double value = lumped.S.F(g, h), estimate = lumped.S.E(g, h);
                INFO(lumped.S.names[static_cast<std::size_t>(g)] << " -> " << lumped.S.names[static_cast<std::size_t>(h)] << ": " << value << " ± "
                     << estimate << ", every row " << every.S.F(g, h) << " ± " << every.S.E(g, h) << ", adaptive " << reference.S.F(g, h)
                     << " ± " << reference.S.E(g, h));
                REQUIRE(std::abs(value - every.S.F(g, h)) <= estimate + every.S.E(g, h) + 1e-12);
                // (The cubes' own estimates are not bounds where a shadow falls between the
                // points: see hemisphere's agreement test. Where solids rest on the floor,
                // adaptive's room rows sum to 0.986399 at 1e-5 and at 1e-7 where the uncovered
                // share is 0.986493: its room-to-room entry is no reference there.)
                const double off = std::abs(value - reference.S.F(g, h));
                if ((g == 0 || h == 0) && (lumps || g != h)) REQUIRE(off <= estimate + reference.S.E(g, h) + 1e-9);
                REQUIRE(off < 1e-4);
            }
    }
    // adaptive's rows give both directions of each pair: every row is computed.
    formfactor::Options a;
    a.method = Method::adaptive;
    a.tolerance = 1e-2;
    a.progress = false;
    REQUIRE(formfactor::compute_surfaces(mesh, rays, a).enclosure == -1);
}

TEST_CASE("formfactor: Matrix Market output reads back with Eigen's loadMarket and ours", "[formfactor]") {
    test::TempDir dir;
    const Run r = run("cornell", Method::hybrid, 150);
    formfactor::write_matrix_market(dir / "F.mtx", r.F, false, "test\ncomment");
    Eigen::SparseMatrix<double> eigen;
    REQUIRE(Eigen::loadMarket(eigen, (dir / "F.mtx").string()));
    const auto ours = formfactor::read_matrix_market(dir / "F.mtx");
    REQUIRE(eigen.rows() == static_cast<Eigen::Index>(r.F.size()));
    for (std::size_t i = 0; i < r.F.size(); i += 5)
        for (std::size_t j = 0; j < r.F.size(); j += 3) {
            REQUIRE(eigen.coeff(i, j) == r.F.value(i, j));  // 17 significant digits round-trip exactly
            REQUIRE(ours.coeff(i, j) == r.F.value(i, j));
        }
    std::ofstream(dir / "bad.mtx") << "%%MatrixMarket matrix coordinate real general\n2 2 1\n3 1 0.5\n";
    REQUIRE_THROWS_WITH(formfactor::read_matrix_market(dir / "bad.mtx"), Catch::Contains("bad.mtx:3: error: entry (3, 1) outside"));
}

TEST_CASE("formfactor: dense storage that does not fit stops with the flag that avoids it", "[formfactor]") {
    const PatchMesh mesh = mesh_scene(load_scene("cornell"), {.max_edge = 150});
    const auto quads = mesh.index_quads();
    const RayScene scene(mesh.vertices, quads);
    formfactor::Options o;
    o.storage = formfactor::Storage::dense;
    o.max_memory = 1000;  // bytes
    o.progress = false;
    REQUIRE_THROWS_WITH(formfactor::compute(mesh, scene, o), Catch::Contains("--storage sparse"));
    o.storage = formfactor::Storage::automatic;  // falls back to sparse
    REQUIRE(formfactor::compute(mesh, scene, o).storage() == formfactor::Storage::sparse);
}

namespace {
/// The options of the distributed-run tests: few samples, a loose tolerance, no progress line.
formfactor::Options distributed_test_options(formfactor::Method method) {
    formfactor::Options o;
    o.method = method;
    o.samples = 4;
    o.tolerance = 1e-3;
    o.progress = false;
    return o;
}

/// One process of a distributed run without MPI: computes the rows `owner` gives it; gather()
/// hands them over to a shared pool, and the last of `processes` to call it assembles.
struct PoolProcess final : formfactor::RowDistribution {
    const std::vector<std::uint32_t> *owner = nullptr;
    std::uint32_t me = 0;
    bool assembles = false;
    std::vector<std::vector<formfactor::RowEntry>> *pool_rows = nullptr;
    std::vector<std::uint8_t> *pool_done = nullptr;
    bool mine(std::size_t i) const override { return (*owner)[i] == me; }
    bool gather(std::vector<std::vector<formfactor::RowEntry>> &rows, std::vector<std::uint8_t> &done, const std::string &failure) const override {
        if (!failure.empty()) throw ResourceError(failure);
        for (std::size_t i = 0; i < rows.size(); ++i)
            if (done[i]) (*pool_rows)[i] = rows[i], (*pool_done)[i] = 1;
        if (!assembles) return false;
        rows = *pool_rows, done = *pool_done;
        return true;
    }
    void agree(const std::string &failure) const override {
        if (!failure.empty()) throw ResourceError(failure);
    }
    std::vector<Routed> route(std::vector<Routed>) const override { throw std::logic_error("not routed here"); }
    void share_rows(std::span<double>) const override { throw std::logic_error("the rows are gathered"); }
    double largest(double) const override { throw std::logic_error("the rows are gathered"); }
    void begin_progress(const std::string &, std::uint64_t, bool) const override {}
    void advance_progress(std::uint64_t) const override {}
    void end_progress() const override {}
};
}  // namespace

TEST_CASE("formfactor: rows dealt to processes in cost-balanced blocks give the same matrix, bit for bit", "[formfactor]") {
    const Scene scene = load_scene("cornell");
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 150});
    const RayScene rays(mesh.vertices, mesh.index_quads());
    for (const formfactor::Method method : {formfactor::Method::hybrid, formfactor::Method::adaptive}) {
        const formfactor::Options o = distributed_test_options(method);
        const formfactor::FormFactors one = formfactor::compute(mesh, rays, o);
        const std::vector<double> costs = formfactor::row_costs(mesh, method);
        for (const std::uint32_t processes : {2u, 3u, 7u}) {
            const std::vector<std::uint32_t> owner = formfactor::deal_rows(costs, processes);
            // At most 16 contiguous blocks per process: every process has a share within 16 of
            // the largest rows of an even one (one per block edge).
            std::vector<double> share(processes, 0);
            std::size_t changes = 0;
            for (std::size_t i = 0; i < owner.size(); ++i) {
                REQUIRE(owner[i] < processes);
                changes += i > 0 && owner[i] != owner[i - 1];
                share[owner[i]] += costs[i];
            }
            CHECK(changes < 16 * processes);
            const double total = std::accumulate(costs.begin(), costs.end(), 0.0), largest = *std::max_element(costs.begin(), costs.end());
            for (double s : share) CHECK(std::abs(s - total / processes) <= 16 * largest);
            // Every process computes its rows; the last assembles: the matrix one process computes.
            std::vector<std::vector<formfactor::RowEntry>> pool_rows(mesh.radiating_patches);
            std::vector<std::uint8_t> pool_done(mesh.radiating_patches, 0);
            formfactor::FormFactors assembled;
            for (std::uint32_t p = 0; p < processes; ++p) {
                PoolProcess process;
                process.owner = &owner, process.me = p, process.assembles = p + 1 == processes;
                process.pool_rows = &pool_rows, process.pool_done = &pool_done;
                formfactor::Options po = o;
                po.distribution = &process;
                formfactor::FormFactors F = formfactor::compute(mesh, rays, po);
                CHECK(F.assembled == process.assembles);
                if (F.assembled) assembled = std::move(F);
            }
            INFO(formfactor::method_name(method) << ", " << processes << " processes");
            REQUIRE(assembled.storage() == one.storage());
            CHECK(assembled.dense_F_ == one.dense_F_);
            CHECK(assembled.dense_E_ == one.dense_E_);
        }
    }
}

namespace {
/// One of several processes that keep their rows, run as threads: route() passes entries
/// through a common table at a barrier, as MPI ranks do with MPI_Alltoallv.
struct KeepingProcess final : formfactor::RowDistribution {
    const std::vector<std::uint32_t> *owner = nullptr;
    std::uint32_t me = 0, count = 1;
    std::vector<std::vector<Routed>> *table = nullptr;  // what each process sent
    std::vector<std::vector<double>> *values = nullptr;  // what each process shared
    std::barrier<> *barrier = nullptr;
    bool mine(std::size_t i) const override { return (*owner)[i] == me; }
    bool keeps_rows() const override { return true; }
    bool gather(std::vector<std::vector<formfactor::RowEntry>> &, std::vector<std::uint8_t> &, const std::string &) const override {
        throw std::logic_error("the rows are kept");
    }
    void agree(const std::string &failure) const override {
        if (!failure.empty()) throw ResourceError(failure);
    }
    std::vector<Routed> route(std::vector<Routed> entries) const override {
        (*table)[me] = std::move(entries);
        barrier->arrive_and_wait();
        std::vector<Routed> mine_now;
        for (std::uint32_t p = 0; p < count; ++p)
            for (const Routed &e : (*table)[p])
                if ((*owner)[e.row] == me) mine_now.push_back(e);
        barrier->arrive_and_wait();  // nobody writes the table again before everyone has read it
        return mine_now;
    }
    void share_rows(std::span<double> per_row) const override {
        (*values)[me].assign(per_row.begin(), per_row.end());
        barrier->arrive_and_wait();
        for (std::size_t i = 0; i < per_row.size(); ++i) per_row[i] = (*values)[(*owner)[i]][i];
        barrier->arrive_and_wait();
    }
    double largest(double x) const override {
        (*values)[me].assign(1, x);
        barrier->arrive_and_wait();
        for (std::uint32_t p = 0; p < count; ++p) x = std::max(x, (*values)[p][0]);
        barrier->arrive_and_wait();
        return x;
    }
    void begin_progress(const std::string &, std::uint64_t, bool) const override {}
    void advance_progress(std::uint64_t) const override {}
    void end_progress() const override {}
};
}  // namespace

TEST_CASE("formfactor: rows kept by several processes hold one process's rows, adaptive's mirrored entries too, and correct them as one process does",
          "[formfactor]") {
    const PatchMesh mesh = mesh_scene(load_scene("cornell"), {.max_edge = 150});
    const RayScene rays(mesh.vertices, mesh.index_quads());
    // Each row as (j, F_ij, E_ij) triples, the same bits or not.
    auto row = [](const formfactor::FormFactors &F, std::size_t i) {
        std::vector<double> out;
        F.for_each_in_row(i, [&](std::size_t j, double f, double e) { out.insert(out.end(), {double(j), f, e}); });
        return out;
    };
    for (const formfactor::Method method : {formfactor::Method::hybrid, formfactor::Method::adaptive})
        for (const formfactor::Storage storage : {formfactor::Storage::dense, formfactor::Storage::sparse}) {
            formfactor::Options o = distributed_test_options(method);
            o.storage = storage;
            const formfactor::FormFactors one = formfactor::compute(mesh, rays, o);
            // The corrections on one process: reciprocity averaged, closure scaled.
            formfactor::FormFactors averaged = one, closed = one;
            formfactor::average_reciprocity(averaged, mesh);
            const int iterations = formfactor::scale_closure(closed, mesh);
            constexpr std::uint32_t processes = 3;
            const std::vector<std::uint32_t> owner = formfactor::deal_rows(formfactor::row_costs(mesh, method), processes);
            std::vector<std::vector<formfactor::RowDistribution::Routed>> table(processes);
            std::vector<std::vector<double>> values(processes);
            std::barrier<> barrier(processes);
            std::vector<KeepingProcess> process(processes);
            std::vector<formfactor::FormFactors> kept(processes), kept_averaged(processes), kept_closed(processes);
            std::vector<int> kept_iterations(processes);
            {
                std::vector<std::jthread> threads;
                for (std::uint32_t p = 0; p < processes; ++p) {
                    process[p].owner = &owner, process[p].me = p, process[p].count = processes;
                    process[p].table = &table, process[p].values = &values, process[p].barrier = &barrier;
                    threads.emplace_back([&, p] {
                        formfactor::Options po = o;
                        po.distribution = &process[p];
                        kept[p] = formfactor::compute(mesh, rays, po);
                        kept_averaged[p] = kept[p], kept_closed[p] = kept[p];
                        formfactor::average_reciprocity(kept_averaged[p], mesh, &process[p]);
                        kept_iterations[p] = formfactor::scale_closure(kept_closed[p], mesh, 1e-12, &process[p]);
                    });
                }
            }
            INFO(formfactor::method_name(method) << (storage == formfactor::Storage::dense ? ", dense" : ", sparse"));
            for (std::uint32_t p = 0; p < processes; ++p) {
                REQUIRE(kept[p].storage() == one.storage());
                CHECK(kept_iterations[p] == iterations);
                for (std::size_t i = 0; i < mesh.radiating_patches; ++i) {
                    REQUIRE(kept[p].holds(i) == (owner[i] == p));
                    if (!kept[p].holds(i)) continue;
                    REQUIRE(row(kept[p], i) == row(one, i));
                    REQUIRE(row(kept_averaged[p], i) == row(averaged, i));
                    REQUIRE(row(kept_closed[p], i) == row(closed, i));
                }
            }
        }
}
