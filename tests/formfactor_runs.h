// Shared by the form-factor tests: one scene meshed, its matrix computed, and the surface matrix.
#pragma once

#include "formfactor/formfactor.h"

#include <catch2/catch.hpp>

#include <string>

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

/// The row/column of surface `name` in a surface matrix; fails the test if there is none.
inline int surface_index(const formfactor::SurfaceMatrix &S, const std::string &name) {
    for (std::size_t k = 0; k < S.names.size(); ++k)
        if (S.names[k] == name) return static_cast<int>(k);
    FAIL("no surface " << name);
    return -1;
}

}  // namespace lambert::test
