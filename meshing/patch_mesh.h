// PatchMesh: the scene subdivided into planar convex patches (quads where a surface is a
// quad, triangles otherwise), with vertices shared between neighbouring patches, also across
// surfaces that meet along an edge, so that no patch edge ends in the middle of another's
// (no T-junctions on shared boundaries). Patch ids are stable: patches are ordered by surface
// (in scene order), radiating surfaces first and obstruction-only surfaces after them, and
// every later module (form factors, radiosity, path tracer) uses them.
#pragma once

#include "meshing/scene.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>

namespace lambert {

struct Patch {
    std::array<std::uint32_t, 4> v{};  // vertex ids, counter-clockwise about the normal; a triangle repeats v[2]
    std::uint32_t surface = 0;         // index into PatchMesh::surfaces
    double area = 0;                   // scene units²
    Normal3 normal{0.0};               // unit
    Point3 centroid{0.0};              // area centroid
    bool is_triangle() const { return v[3] == v[2]; }
    int vertex_count() const { return is_triangle() ? 3 : 4; }
};

struct PatchSurface {
    std::string name;
    Material material;
    Vector3 velocity{0.0};
    bool obstruction_only = false;
    double area = 0;                  // Σ of its patches' areas
    std::uint32_t first_patch = 0;    // its patches are [first_patch, first_patch + patch_count)
    std::uint32_t patch_count = 0;
};

struct PatchMesh {
    std::vector<Point3> vertices;        // #V
    std::vector<Patch> patches;          // #P
    std::vector<PatchSurface> surfaces;  // #S, in scene order
    std::uint32_t radiating_patches = 0;  // patches [0, radiating_patches) are not obstruction-only
    double max_edge = 0;                 // the edge length the mesh was made for

    /// The patch's corner points (3 or 4).
    std::span<const Point3> corners(std::uint32_t patch, std::array<Point3, 4> &storage) const;
    /// Index quads for RayScene (triangles repeat their third vertex).
    std::vector<std::array<std::uint32_t, 4>> index_quads() const;
};

struct MeshingOptions {
    double max_edge = 0;    // > 0: no patch edge longer than this (scene units); ∞: faces as they are
    int target_patches = 0;  // > 0 (and max_edge = 0): about this many patches in all
    std::size_t max_memory = 0;  // the memory budget (memory_budget: 0 is 80 % of what is available)
};

/// What every command holds per patch at least (the patch, its share of the vertices, the ray
/// scene's triangles and BVH), for the guard in mesh_scene.
inline constexpr double kBytesPerPatch = 200;

/// Subdivides every surface: planar convex quads close to parallelograms into regular grids of
/// near-square quads (opposite sides of a quad, and the sides they share an edge with, get the
/// same number of divisions), everything else into well-shaped triangles (CGAL isotropic
/// remeshing with the boundary kept). Throws InputError naming the surface on failure.
PatchMesh mesh_scene(const Scene &scene, const MeshingOptions &options);

/// Binary little-endian PLY: vertices (double x, y, z) and faces (vertex_indices, int surface,
/// double area), with the surface names as comments. Written atomically.
void write_patches_ply(const std::filesystem::path &path, const PatchMesh &mesh);
/// CSV `id,surface,area,cx,cy,cz,nx,ny,nz`, one row per patch in patch-id order; `surface` is
/// the surface's name. Written atomically.
/// With `columns` (",name,..." after the header's) and `values` (patch id → ",v,..." of as many
/// fields), more columns at the end of each line.
void write_patches_csv(const std::filesystem::path &path, const PatchMesh &mesh, const std::string &columns = {},
                       const std::function<std::string(std::size_t)> &values = {});

}  // namespace lambert
