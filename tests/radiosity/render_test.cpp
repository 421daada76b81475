// The radiosity renderer: the furnace box renders as B/π everywhere (flat, smooth, box and Gaussian filters), same bits for any
// thread count.
#include "core/film.h"
#include "core/ray_scene.h"
#include "formfactor/formfactor.h"
#include "radiosity/furnace.h"
#include "radiosity/render.h"

#include <catch2/catch.hpp>

using namespace lambert;

TEST_CASE("render: the furnace box is B/π in every pixel, flat or smooth, any filter, any thread count", "[render]") {
    const test::Furnace furnace(256);
    const radiosity::System system = radiosity::make_system(furnace.mesh, furnace.F);
    radiosity::Options o;
    o.tol = 1e-10;
    const radiosity::Solution solution = radiosity::solve(system, o);
    Image first;
    for (const char *filter : {"box", "gaussian"})
        for (bool smooth : {false, true})
            for (int threads : {1, 2}) {
                INFO(filter << (smooth ? " smooth" : " flat") << ", " << threads << " threads");
                radiosity::RenderOptions r;
                r.spp = 4;
                r.filter = make_filter(filter);
                r.smooth = smooth;
                r.threads = threads;
                r.progress = false;
                const Image image = radiosity::render_solution(furnace.mesh, furnace.rays, *furnace.scene.camera, solution.B, r).image;
                REQUIRE(image.width == furnace.scene.camera->width);
                for (float v : image.pixels) REQUIRE(v == Approx(2.0 / kPi).epsilon(1e-6));
                if (std::string(filter) == "box" && !smooth) {
                    if (threads == 1) first = image;
                    else REQUIRE(image.pixels == first.pixels);
                }
            }
}

TEST_CASE("render: smooth shading interpolates vertex radiosity within a surface only", "[render]") {
    // Two unit squares sharing an edge, on different surfaces, with different B: the vertex
    // values on the shared edge stay those of each surface (no bleeding across).
    const Scene scene = parse_scene_json(R"({"surfaces": [
        {"name": "a", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0,0,0], "edge1": [1,0,0], "edge2": [0,1,0]},
        {"name": "b", "material": {"rho": 0.5}, "type": "rectangle", "corner": [1,0,0], "edge1": [1,0,0], "edge2": [0,1,0]}]})",
                                         "t.json", ".");
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = 0.5});
    radiosity::Radiosity B(static_cast<Eigen::Index>(mesh.patches.size()), 3);
    for (Eigen::Index i = 0; i < B.rows(); ++i) B.row(i).setConstant(mesh.patches[i].surface == 0 ? 1.0 : 3.0);
    const auto corners = radiosity::corner_radiosity(mesh, B);
    for (std::size_t i = 0; i < mesh.patches.size(); ++i)
        for (const auto &c : corners[i]) REQUIRE(c(0) == (mesh.patches[i].surface == 0 ? 1.0 : 3.0));
    // Inside a patch with varying corners the interpolation is bilinear: at the centroid of a
    // square, the mean of the corners.
    std::array<Eigen::RowVector3d, 4> ramp{Eigen::RowVector3d(0, 0, 0), Eigen::RowVector3d(1, 1, 1), Eigen::RowVector3d(2, 2, 2),
                                           Eigen::RowVector3d(1, 1, 1)};
    REQUIRE(radiosity::interpolate(mesh, 0, mesh.patches[0].centroid, ramp)(0) == Approx(1.0));
}

TEST_CASE("render: smooth shading keeps a surface's creases sharp and smooths its gentle folds", "[render]") {
    // One surface of two unit squares sharing the edge x = 1, B = 1 on the first and 3 on the
    // second, folded by `angle`: at 90° (a box's edge) the shared corners keep each square's own
    // value; at 10° (a tessellated curve) they take the area average, 2.
    for (const double angle_deg : {90.0, 10.0}) {
        const double a = angle_deg * kPi / 180;
        const Point3 p0(1, 0, 0), p1(1, 1, 0), p2(1 + std::cos(a), 1, std::sin(a)), p3(1 + std::cos(a), 0, std::sin(a));
        Surface s;
        s.name = "folded";
        s.material.rho = RGB(0.5);
        s.faces.push_back({{Point3(0, 0, 0), p0, p1, Point3(0, 1, 0)}, {}});
        s.faces.push_back({{p0, p3, p2, p1}, {}});
        Scene scene;
        scene.source = "folded";
        scene.surfaces.push_back(s);
        const PatchMesh mesh = mesh_scene(scene, {.max_edge = 2});
        REQUIRE(mesh.patches.size() == 2);
        REQUIRE(mesh.patches[0].normal.z > 0.99);
        REQUIRE(std::abs(glm::dot(mesh.patches[0].normal, mesh.patches[1].normal) - std::cos(a)) < 1e-9);
        radiosity::Radiosity B(2, 3);
        B.row(0).setConstant(1.0);
        B.row(1).setConstant(3.0);
        const auto corners = radiosity::corner_radiosity(mesh, B);
        for (std::uint32_t i = 0; i < 2; ++i)
            for (int k = 0; k < 4; ++k) {
                const bool shared = glm::length(mesh.vertices[mesh.patches[i].v[k]] - p0) < 1e-12 ||
                                    glm::length(mesh.vertices[mesh.patches[i].v[k]] - p1) < 1e-12;
                const double own = B(i, 0), expected = shared && angle_deg < 30 ? 2.0 : own;
                CAPTURE(angle_deg, i, k);
                REQUIRE(corners[i][k](0) == Approx(expected).epsilon(1e-12));
            }
    }
}
