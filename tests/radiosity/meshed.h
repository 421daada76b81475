// A scene meshed at max edge h with its ray scene, as the radiosity solvers' tests need it.
#pragma once

#include "core/ray_scene.h"
#include "meshing/patch_mesh.h"

#include <string>
#include <utility>

namespace lambert::test {

struct Meshed {
    Scene scene;
    PatchMesh mesh;
    std::vector<std::array<std::uint32_t, 4>> quads;
    RayScene rays;
    Meshed(const std::string &name, double h) : Meshed(load_scene(name), h) {}
    Meshed(Scene s, double h)
        : scene(std::move(s)), mesh(mesh_scene(scene, {.max_edge = h})), quads(mesh.index_quads()), rays(mesh.vertices, quads) {}
};

}  // namespace lambert::test
