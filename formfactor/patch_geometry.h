// The geometry of a patch mesh that every form-factor method shares, computed once per
// matrix: each patch's corners, size and sampler; what can block (blockers, closed shells,
// convex solids, coplanar faces, tiles); and the enclosing surface that lets the surface matrix
// do without its rows. Internal to formfactor/.
#pragma once

#include "core/math.h"
#include "core/sampling.h"
#include "formfactor/shaft.h"
#include "meshing/patch_mesh.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace lambert::formfactor {

/// Corners and sizes of every patch, computed once per matrix, and a uniform sampler for each:
/// the same map as warp::square_to_uniform_polygon (parallelograms bilinearly, anything else
/// by its area-weighted fan), with the per-patch work done here instead of per sample.
struct PatchGeometry {
    explicit PatchGeometry(const PatchMesh &mesh);
    std::span<const Point3> polygon(std::uint32_t i) const { return {corners[i].data(), static_cast<std::size_t>(count[i])}; }
    Point3 sample(std::uint32_t i, Point2 u) const;
    std::vector<std::array<Point3, 4>> corners;
    std::vector<int> count;
    std::vector<double> diameter;
    std::vector<double> radius;  // of the sphere about the patch's centroid that holds it
    double scene_diagonal = 0;               // of every patch's bounding box
    std::vector<std::uint8_t> parallelogram;
    std::vector<double> first_fan_fraction;  // area of triangle (0,1,2) over the quad's area
    // blocks[k]: patch k can block a segment between two points of the scene, because scene
    // corners lie more than 1e-9 of the scene's size on both sides of its plane. A patch on the
    // scene's convex hull (a room's wall) can only touch such a segment at an end or run along
    // it in its plane, which hides nothing that cosines do not already weigh 0.
    std::vector<std::uint8_t> blocks;
    // scene_in_front[k]: scene corners lie more than 1e-9 of its size in front of patch k's plane
    // (a wall that cannot block has the room in front; a box's foot on the floor, nothing).
    std::vector<std::uint8_t> scene_in_front;
    PolygonBvh bvh;  // the patches that can block, obstruction-only ones included (shaft culling)
    // Closed shells: sets of patches that join edge to edge (corners welded within 1e-9 of the
    // scene's size), every edge shared by exactly two of them with opposite directions, so that
    // they bound a volume. shell[k]: the shell patch k belongs to, −1 none. shell_outward[s]: the
    // normals point out of the volume (the unbounded side is the side they face); shell_lo,
    // shell_hi[s]: its bounding box.
    // A shell may also be closed by caps: flat loops of its boundary, each with the whole scene
    // on one side of its plane (a building without a bottom standing on the ground, a fin on
    // its base plate), which no segment between two points of the scene can cross, or held by
    // a blocking face in its plane (a table leg's top under the table), which blocks every
    // segment that crosses the cap, so that the capped volume blocks what its patches do. shell_caps[s]: the caps' planes, normals the
    // way the shell's patches' go (empty for a shell its patches close).
    std::vector<int> shell;
    std::vector<std::uint8_t> shell_outward;
    std::vector<Point3> shell_lo, shell_hi;
    std::vector<std::vector<Plane>> shell_caps;
    // enclosed: every patch radiates, and the walls (the patches that cannot block and have the
    // scene in front of their planes) close up edge to edge by themselves: a convex room, with
    // solids resting on its floor or not. Together they bound a convex volume that holds
    // everything, so every ray from a point of the scene meets a patch, and a point's factors to
    // the patches' fronts sum to 1 less what the backs of blockers take (a one-sided panel seen
    // from behind); patches that face away from the whole scene see nothing. Open scenes (a
    // sky), rooms that are not convex (an L-shaped room, whose walls can block), walls meshed
    // apart (T-junctions) and obstruction-only patches: not enclosed.
    bool enclosed = false;
    // shell_planes[s]: where shell s bounds a convex solid, its faces' distinct planes, normals
    // out of it (every corner of the shell within 1e-9 of the scene's size behind each); empty
    // for a shell that is not convex or has more than kMaxShellPlanes of them.
    static constexpr std::size_t kMaxShellPlanes = 64;
    std::vector<std::vector<Plane>> shell_planes;
    // Solids: the convex shells (shell_planes) whose normals point out (a box standing in a
    // room; a patch of one that cannot block, such as its foot on the floor, faces away from
    // every point of the scene). solid_corners[s]: its corners, the shell's corners on
    // three or more of its planes (within 1e-9 of the scene's size), each once, with the mask of
    // the planes they lie on in solid_corner_planes[s] (two corners with two planes in common
    // span an edge); empty for any other shell, and for a solid of more than kMaxSolidCorners
    // corners. The hemisphere views put a solid seen from outside in their trees as its outline.
    static constexpr std::size_t kMaxSolidCorners = 12;
    std::vector<std::vector<Point3>> solid_corners;
    std::vector<std::vector<std::uint64_t>> solid_corner_planes;
    // Faces: sets of at least two patches that can block, of one plane (any surfaces), that
    // join edge to edge (shared vertex ids) into one convex polygon of at most kMaxFaceCorners
    // corners (a box's side meshed into a grid). face[k]: the face patch k belongs to, −1 none;
    // face_patches[f], its patches; face_polygon[f], its corners, counter-clockwise about the
    // patches' normal. The hemisphere views put the faces in their trees instead of the patches.
    static constexpr std::size_t kMaxFaceCorners = 8;
    std::vector<int> face;
    std::vector<std::vector<std::uint32_t>> face_patches;
    std::vector<std::vector<Point3>> face_polygon;
    // Feet: feet[k], the patches that lie in patch k's plane facing it and overlap it
    // (hemisphere::rests_on: a solid's bottom on the floor, a leg's top under the table) and
    // close a solid (a shell's patch, or one on a capped shell's cap; not a lone panel back to
    // back with k), found among the patches of its plane. Points of k under one touch its
    // solid and see nothing.
    std::vector<std::vector<std::uint32_t>> feet;
    std::vector<std::uint8_t> closes_solid;  // per patch: a foot's condition above (a thick shell's patch, or on a capped shell's cap)
    // Tiles: radiating patches of one plane (any surfaces) gathered by their centroids into
    // squares about three patch diameters wide (a wall's grid in blocks of about 3 × 3), for the
    // hemisphere rows' shafts: a shaft to a tile's polygon (the patches' bounding rectangle in
    // their plane, 1e-9 of the scene larger, counter-clockwise about their normal) holds the
    // shaft to each of its patches. tile[k]: the tile of patch k, −1 none (alone in its square).
    std::vector<int> tile;
    std::vector<std::vector<std::uint32_t>> tile_patches;
    std::vector<std::vector<Point3>> tile_polygon;
};

/// A uniform point of patch i for u ∈ [0,1)² (inline: the estimators call it per sample).
inline Point3 PatchGeometry::sample(std::uint32_t i, Point2 u) const {
    const auto &c = corners[i];
    if (count[i] == 4 && parallelogram[i]) return c[0] + u.x * (c[1] - c[0]) + u.y * (c[3] - c[0]);
    if (count[i] == 3 || u.x < first_fan_fraction[i])
        return warp::square_to_uniform_triangle(c[0], c[1], c[2], {count[i] == 3 ? u.x : u.x / first_fan_fraction[i], u.y});
    const double ux = std::min((u.x - first_fan_fraction[i]) / (1 - first_fan_fraction[i]), 0x1.fffffffffffffp-1);
    return warp::square_to_uniform_triangle(c[0], c[2], c[3], {ux, u.y});
}

/// The plane a patch lies in, its normal pointing to the side it faces.
inline Plane plane_of(const Patch &p) { return {p.normal, glm::dot(p.normal, p.centroid)}; }

/// Fills g.blocks and g.scene_in_front from g's corners and the patches' planes (PatchGeometry's constructor calls it).
void find_blockers(PatchGeometry &g, const PatchMesh &mesh);

/// Fills g.shell, g.shell_outward, g.shell_caps and the shells' boxes from g's corners (PatchGeometry's constructor calls it, after find_faces).
void find_shells(PatchGeometry &g);
/// Whether the scene is enclosed (PatchGeometry::enclosed), from g's corners, g.blocks and g.scene_in_front.
bool is_enclosed(const PatchGeometry &g, const PatchMesh &mesh);
/// Fills g.shell_planes, g.solid_corners and g.solid_corner_planes from the shells and the
/// patches' planes (PatchGeometry's constructor calls it, after find_blockers).
void find_convex_shells(PatchGeometry &g, const PatchMesh &mesh);
/// Fills g.face, g.face_patches and g.face_polygon (PatchGeometry's constructor calls it, after find_blockers, before find_shells).
void find_faces(PatchGeometry &g, const PatchMesh &mesh);
/// Fills g.feet (PatchGeometry's constructor calls it, after find_shells).
void find_feet(PatchGeometry &g, const PatchMesh &mesh);
/// Fills g.tile, g.tile_patches and g.tile_polygon (PatchGeometry's constructor calls it).
void find_tiles(PatchGeometry &g, const PatchMesh &mesh);

/// The surface of the scene that encloses everything else, where the surface matrix can do
/// without its patches' rows (compute_surfaces): every ray from it hits the front of a patch,
/// except from where solids rest on it, so its rows sum to its uncovered share, and its entries
/// to the others follow from theirs by reciprocity. It is one closed shell of radiating
/// patches, none of which can block, with the normals inward (so it bounds a convex room);
/// every other patch is a patch of a convex solid (PatchGeometry::shell_planes, normals out) or
/// a patch that cannot block and faces into the room (no corner of the room behind it); and no
/// patch is obstruction-only. Each room patch lies strictly outside each solid (all its corners
/// more than 1e-9 of the scene's size in front of one of the solid's planes, or all the solid's
/// in front of the patch's own), or the solid rests on it (a box on the floor, against a wall):
/// from the part the solid covers (the patch clipped to the solid, one of the solid's faces)
/// every ray meets the solid's inside. Two solids covering the same part of a patch (overlapping)
/// disqualify the room.
struct Enclosure {
    int surface = -1;     // its index in mesh.surfaces, −1 where no surface is such
    double row_sum = 1;   // Σ_{i∈G} A_i Σ_j F_ij / A_G: the share of its area that no solid covers
};
Enclosure enclosure_surface(const PatchMesh &mesh, const PatchGeometry &g);

/// Whether some of A_j lies strictly in front of A_i's plane and some of A_i in front of A_j's:
/// otherwise F_ij = F_ji = 0 exactly (one-sided planar patches).
bool faces_each_other(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::uint32_t j);

}  // namespace lambert::formfactor
