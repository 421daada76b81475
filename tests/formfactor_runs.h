// Shared by the form-factor tests: one scene meshed, its matrix computed, and the surface matrix.
#pragma once

#include "formfactor/analytic.h"
#include "formfactor/formfactor.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace lambert::test {

struct FormFactorRun {
    PatchMesh mesh;
    formfactor::FormFactors F;
    formfactor::SurfaceMatrix S;
};

/// The scene meshed at max_edge, F by `options` (progress off) with Embree visibility.
inline FormFactorRun run_formfactors(const Scene &scene, double max_edge, formfactor::Options options) {
    FormFactorRun r;
    r.mesh = mesh_scene(scene, {.max_edge = max_edge});
    const auto quads = r.mesh.index_quads();
    const RayScene rays(r.mesh.vertices, quads);
    options.progress = false;
    r.F = formfactor::compute(r.mesh, rays, options);
    r.S = formfactor::aggregate_surfaces(r.F, r.mesh);
    return r;
}

/// run_formfactors with the options the estimator tests vary (seed 7).
inline FormFactorRun run_method(const Scene &scene, formfactor::Method method, double max_edge, double tolerance, int samples = 0,
                                int threads = 0, formfactor::Storage storage = formfactor::Storage::automatic) {
    formfactor::Options o;
    o.method = method;
    o.tolerance = tolerance;
    o.samples = samples;
    o.seed = 7;
    o.threads = threads;
    o.storage = storage;
    return run_formfactors(scene, max_edge, o);
}

/// Two unit squares one apart (bottom facing up, top facing down) and an obstruction-only
/// rectangle at height z spanning [x0, x1] × [y0, y1].
inline Scene squares_with(double x0, double x1, double y0, double y1, double z) {
    std::ostringstream s;
    s << R"({"name": "squares", "surfaces": [
      {"name": "bottom", "material": {"rho": 0.5}, "type": "rectangle", "corner": [0, 0, 0], "edge1": [1, 0, 0], "edge2": [0, 1, 0]},
      {"name": "top", "material": {"rho": 0.5, "E": 1}, "type": "rectangle", "corner": [0, 0, 1], "edge1": [0, 1, 0], "edge2": [1, 0, 0]},
      {"name": "block", "material": {"rho": 0.5}, "type": "rectangle", "obstruction_only": true, "corner": [)"
      << x0 << "," << y0 << "," << z << R"(], "edge1": [)" << x1 - x0 << R"(, 0, 0], "edge2": [0, )" << y1 - y0 << R"(, 0]}]})";
    return parse_scene_json(s.str(), "squares", ".");
}

/// A closed 6 × 3 × 6 room with 2 × 2 floating cubes, every cube face its own surface.
inline Scene room_with_cubes() {
    std::ostringstream s;
    s << R"({"name": "cubes", "surfaces": [{"name": "room", "material": {"rho": 0.5, "E": 1}, "type": "box", "min": [0,0,0], "max": [6,3,6], "normals": "inward"})";
    const char *faces[6] = {"-x", "+x", "-y", "+y", "-z", "+z"};
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
            for (int f = 0; f < 6; ++f) {
                const double x = 1.5 + 2.6 * a, z = 1.3 + 2.9 * b, y = 0.9 + 0.5 * (a + b);
                s << R"(, {"name": "c)" << a << b << faces[f] << R"(", "material": {"rho": 0.5}, "type": "box", "min": [)" << x << "," << y
                  << "," << z << "], \"max\": [" << x + 0.8 << "," << y + 0.8 << "," << z + 0.8 << "], \"omit\": [";
                for (int g = 0, first = 1; g < 6; ++g)
                    if (g != f) s << (first ? "" : ",") << "\"" << faces[g] << "\"", first = 0;
                s << "]}";
            }
    s << "]}";
    return parse_scene_json(s.str(), "cubes", ".");
}

/// A closed 6 × 3 × 6 room around convex solids of no particular orientation, each face its own
/// surface: a box turned about two axes, a triangular prism standing on the floor (its foot
/// cannot block), a tetrahedron, and a box turned about the vertical resting on the floor. Faces
/// are wound counter-clockwise seen from outside the solid. With `lift`, the prism and the
/// resting box float that high above the floor: every solid then stands clear of the walls.
inline Scene room_with_turned_solids(double lift = 0) {
    std::ostringstream s;
    s << R"({"name": "turned", "surfaces": [{"name": "room", "material": {"rho": 0.5, "E": 1}, "type": "box", "min": [0,0,0], "max": [6,3,6], "normals": "inward"})";
    int surface = 0;
    auto solid = [&](const std::vector<Point3> &v, const std::vector<std::vector<int>> &faces) {
        Point3 centre(0.0);
        for (const Point3 &p : v) centre += p / double(v.size());
        for (std::vector<int> f : faces) {
            Vector3 n(0.0);  // Newell's normal
            for (std::size_t k = 0; k < f.size(); ++k) n += glm::cross(v[f[k]] - centre, v[f[(k + 1) % f.size()]] - centre);
            if (glm::dot(n, v[f[0]] - centre) < 0) std::reverse(f.begin(), f.end());
            s << R"(, {"name": "s)" << surface++ << R"(", "material": {"rho": 0.5}, "type": "mesh", "vertices": [)";
            for (std::size_t k = 0; k < f.size(); ++k) s << (k ? ", " : "") << "[" << v[f[k]].x << ", " << v[f[k]].y << ", " << v[f[k]].z << "]";
            s << "], \"faces\": [[";
            for (std::size_t k = 0; k < f.size(); ++k) s << (k ? ", " : "") << k;
            s << "]]}";
        }
    };
    const std::vector<std::vector<int>> box_faces{{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    auto box = [&](const Point3 &centre, const Vector3 &half, double about_y, double about_x) {
        std::vector<Point3> v;
        for (int k = 0; k < 8; ++k) {
            Vector3 p((k & 1 ? 1 : -1) * half.x, (k & 2 ? 1 : -1) * half.y, (k & 4 ? 1 : -1) * half.z);
            p = {p.x, std::cos(about_x) * p.y - std::sin(about_x) * p.z, std::sin(about_x) * p.y + std::cos(about_x) * p.z};
            p = {std::cos(about_y) * p.x + std::sin(about_y) * p.z, p.y, -std::sin(about_y) * p.x + std::cos(about_y) * p.z};
            v.push_back(centre + p);
        }
        solid(v, box_faces);
    };
    box({2, 1.2, 2}, {0.5, 0.3, 0.4}, 0.52, 0.35);
    const double l = lift, top = 1.5 + lift;
    solid({{3.5, l, 1}, {5, l, 1.5}, {4, l, 2.8}, {3.5, top, 1}, {5, top, 1.5}, {4, top, 2.8}}, {{0, 1, 2}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}});
    solid({{1, 2, 4}, {2.5, 2.2, 4.5}, {1.5, 2.8, 5}, {1.8, 1.6, 5.2}}, {{0, 1, 2}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}});
    box({4, 0.4 + lift, 4.5}, {0.6, 0.4, 0.3}, 0.785, 0);
    s << "]}";
    return parse_scene_json(s.str(), "turned", ".");
}

/// A surface-to-surface factor of a built-in analytic scene and its closed form.
struct ClosedFormCase {
    const char *scene, *from, *to;
    double exact;
};

/// The closed forms the exact-visibility estimators must meet to 1e-5: parallel squares at
/// distances 1, 0.5 and 2, perpendicular squares, the obstructed quadrant (¾ of the open value
/// by symmetry) and the closed cube's opposite and adjacent faces.
inline std::vector<ClosedFormCase> closed_form_cases() {
    return {
        {"parallel_squares", "bottom", "top", analytic::parallel_rectangles(1, 1, 1)},
        {"parallel_squares_0.5", "bottom", "top", analytic::parallel_rectangles(1, 1, 0.5)},
        {"parallel_squares_2", "bottom", "top", analytic::parallel_rectangles(1, 1, 2)},
        {"perpendicular_squares", "floor", "wall", analytic::perpendicular_rectangles(1, 1, 1)},
        {"obstructed_squares", "bottom", "top", 0.75 * analytic::parallel_rectangles(1, 1, 1)},
        {"furnace_box", "z0", "z1", analytic::parallel_rectangles(1, 1, 1)},
        {"furnace_box", "z0", "x0", analytic::perpendicular_rectangles(1, 1, 1)},
    };
}

/// The row/column of surface `name` in a surface matrix; fails the test if there is none.
inline int surface_index(const formfactor::SurfaceMatrix &S, const std::string &name) {
    for (std::size_t k = 0; k < S.names.size(); ++k)
        if (S.names[k] == name) return static_cast<int>(k);
    FAIL("no surface " << name);
    return -1;
}

}  // namespace lambert::test
