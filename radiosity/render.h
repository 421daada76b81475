// The radiosity solution as an image through the scene's camera: Embree primary rays, the
// film's stratified pixel samples and reconstruction filter (core/film.h, the path tracer's
// too), radiance L = B/π, so the image compares pixel for pixel with a path-traced one.
// Flat shading uses each patch's B; smooth shading interpolates vertex radiosity, the
// area-weighted mean of the adjacent patches of the same surface only (never across a crease
// or into another surface), bilinearly on quads and linearly on triangles.
#pragma once

#include "core/film.h"
#include "core/ray_scene.h"
#include "meshing/patch_mesh.h"
#include "radiosity/radiosity.h"

#include <array>

namespace lambert::radiosity {

/// Per patch, B at its corners, in corner order: the area average over the patches of its surface
/// that share the vertex and lie within 30° of its plane (creases stay sharp).
std::vector<std::array<Eigen::RowVector3d, 4>> corner_radiosity(const PatchMesh &mesh, const Radiosity &B);

/// B at point p of patch i, interpolated from its corners.
Eigen::RowVector3d interpolate(const PatchMesh &mesh, std::uint32_t patch, const Point3 &p,
                               const std::array<Eigen::RowVector3d, 4> &corners);

struct RenderOptions {
    int spp = 16;
    int batches = 1;  // ≥ 2: per-pixel variance of the pixel sampling (core/film.h)
    int width = 0, height = 0;  // 0: the camera's
    std::size_t max_memory = 0;  // the film's budget in bytes (0: 80% of what is available)
    Filter filter;
    bool smooth = false;
    std::uint64_t seed = 0;
    int threads = 0;
    bool progress = true;
};

/// Linear radiance image (W/(m²·sr)). Misses, back faces and obstruction-only patches are black.
FilmResult render_solution(const PatchMesh &mesh, const RayScene &scene, const Camera &camera, const Radiosity &B,
                           const RenderOptions &options);

}  // namespace lambert::radiosity
