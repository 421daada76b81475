// Internal to formfactor/hemisphere/: the geometry of one entry F_ij of a row, as pure functions
// of the two patches. These find where the integrand f_j(x) = F(x → what x sees of A_j), as x
// runs over patch i, is not smooth, so that the row's quadrature cells can be cut along it:
// - a chord: where A_j's plane cuts patch i (f_j is 0 behind the plane and falls to 0 at it
//   like the distance in front: a kink);
// - standing on: A_j touches that chord (a panel standing on the patch: f_j jumps there);
// - a contact: A_j touches an edge or chord of patch i along a segment (f_j is logarithmically
//   singular along it, and at the segment's ends where they lie inside the edge);
// - pieces: patch i cut along such planes into regions that quadrature rules take.
#pragma once

#include "formfactor/shaft.h"

#include <array>
#include <optional>
#include <span>
#include <vector>

namespace lambert::formfactor::hemisphere {

/// Whether the segment a → b meets the convex solid bounded by `planes` (normals out), grown by
/// eps (every plane moved out by eps).
bool meets_solid(const Point3 &a, const Point3 &b, std::span<const Plane> planes, double eps);
/// Whether one convex solid hides all of polygon `q` from all of polygon `p`: every segment
/// from a corner of p to a corner of q meets it. For a convex solid S and a point b, the points
/// a whose segment to b meets S make a convex set, {b + λ(s − b) : s ∈ S, λ ≥ 1}, so the
/// corners decide for every pair of points. A segment that meets S without entering it lies in
/// a plane that touches S, which a set of pairs of positive measure can do only where p and q
/// lie in one such plane, and then they do not see each other anyway; the growth by eps
/// counts pairs that pass within eps of S as hidden, a measure of order eps.
bool hides_all(std::span<const Point3> p, std::span<const Point3> q, std::span<const Plane> planes, double eps);

/// Patch i, the row's emitter, as the entries' geometry needs it.
struct RowPatch {
    std::span<const Point3> polygon;  // convex, counter-clockwise about `normal`
    Normal3 normal{0.0, 0.0, 1.0};
    Plane plane;
    double diameter = 0;
    double scene_eps = 0;  // kSceneEps · the scene's diagonal: lengths that count as 0
    /// kRelEps · diameter: how far a corner must lie from a plane to be off it.
    double rel_eps() const;
    /// |area| of the patch.
    double area() const;
};

/// Whether the plane has corners of the polygon more than eps on both sides.
bool cuts(const Plane &h, std::span<const Point3> polygon, double eps);

/// The distance between segment [a, b] and a convex polygon in the same plane (normal n, corners
/// counter-clockwise about it): 0 where they meet (the segment clipped to the polygon's edges,
/// Cyrus–Beck), else the least corner-to-segment distance.
double segment_polygon_distance(const Point3 &a, const Point3 &b, std::span<const Point3> polygon, const Normal3 &n);

/// The distance from p to a convex polygon (normal n, corners counter-clockwise about it): to
/// its plane where p's foot lies inside it, else to the nearest edge.
double point_polygon_distance(const Point3 &p, std::span<const Point3> polygon, const Normal3 &n);

using Chord = std::array<Point3, 2>;

/// Where `plane` cuts patch i (corners more than rel_eps() on both sides): the chord between the
/// corners on the plane and where edges cross it (patch i is convex: two points); none where it
/// does not cut.
std::optional<Chord> chord(const RowPatch &i, const Plane &plane);

/// Whether a polygon (normal n) stands on patch i: its plane cuts patch i along a chord that the
/// polygon touches (within scene_eps).
bool stands_on(const RowPatch &i, std::span<const Point3> polygon, const Normal3 &n, const Plane &plane);

/// Whether a chord through patch i lies on one of the planes (within scene_eps).
bool on_cut(const RowPatch &i, const Chord &c, std::span<const Plane> cuts);

/// Whether `plane` cuts patch i along a line that is not on one of the planes `cuts`.
bool kinked(const RowPatch &i, const Plane &plane, std::span<const Plane> cuts);

/// Where A_j touches an edge of patch i, or the chord that its plane cuts through patch i
/// (A_j stands on it): the segment [a, b] of the edge or chord it touches, and the planes across
/// it through the segment's ends that lie inside the edge or chord (none where A_j touches all
/// of it).
struct Contact {
    Point3 a{0.0}, b{0.0};
    std::vector<Plane> cuts;
};
std::optional<Contact> contact(const RowPatch &i, std::span<const Point3> polygon_j, const Plane &plane_j);

/// Feet: a convex polygon (normal n, counter-clockwise about it) lying in patch i's plane (within
/// scene_eps) and facing the other way, that overlaps patch i by more than kRelEps of its area:
/// the bottom face of a solid resting on patch i. The points of patch i under it touch it and
/// see nothing. foot_sides() gives the planes across patch i through its edges (inside > 0),
/// under() whether a point of patch i's plane lies under it.
bool rests_on(const RowPatch &i, std::span<const Point3> polygon, const Normal3 &n);
std::vector<Plane> foot_sides(std::span<const Point3> foot, const Normal3 &n);
bool under(const Point3 &p, std::span<const Plane> sides, double eps);
/// Leaves out the regions whose centre lies under one of the feet (each given by its sides): the
/// regions are cut along the feet's sides first, so each lies wholly under a foot or beside it.
void drop_under_feet(std::vector<Region> &regions, std::span<const std::vector<Plane>> feet, double eps);

/// Kinks from occluders: where a point x of patch i crosses a plane through two parallel lines
/// that x then sees aligned, f_j has a kink (a jump in its first derivative; at the events of
/// general position it is continuously differentiable). As a shadow's straight edge sweeps
/// across A_j parallel to an edge of it, the part hidden grows at once along the whole edge, so
/// its area's rate jumps; likewise where x crosses an occluder face's plane (the face is seen
/// edge on and leaves the outline). Axis-aligned scenes are full of such pairs: a louvre slat's
/// edge and the next slat's, a box's edge and a ceiling patch's. A quadrature rule converges on
/// a kink only at the first order, and two of its levels can agree by chance: the views' rules
/// at two levels 60× apart, 3.4× short of the true error, on the louvres' wall → slat entries.
///
/// kink_events adds to `out` (not repeating a chord on a plane of `known` or of `out`) the planes
/// across patch i of the events between (a) an occluder edge (`occluder_edges`: those that can
/// be on the outline of what the occluders hide) and a parallel edge of the receiver J (A_j's
/// part in front of patch i), where from some point of the chord the occluder edge's image on
/// the receiver edge's line overlaps it (checked at the chord's ends: the images move
/// monotonically along it); (b) an occluder face (`faces`, its plane and corners) whose plane
/// cuts J. Lines within kParallel of one direction count as parallel (a near-parallel pair
/// kinks over a width that no rule at the cells' scale sees). A pair less parallel than that
/// but within kNearParallel kinks f_j over the band of patch i between the planes through the
/// occluder edge and the receiver edge's two ends, where the edge's image sweeps across the
/// receiver's: where that band is at most kNarrowBand of patch i's diameter wide, it counts as
/// one kink along the plane through the occluder edge and the receiver edge's middle, and
/// `widths` (when given; 0 for the other events) gets the band's width, its distance to either
/// side, over which slope_jump measures the kink. Two occluder edges that line up
/// (a gap between two occluders closing) kink f_j too; they are not searched: their pairs grow
/// as the square of the shaft's edges (60 % of the fins' time), and on the louvres, where such
/// gaps are everywhere, searching them changed no entry.
struct Segment {
    Point3 a{0.0}, b{0.0};
};
struct Face {
    Plane plane;
    std::span<const Point3> corners;
};
inline constexpr double kParallel = 1e-6;
inline constexpr double kNearParallel = 0.2;  // the sine of the angle between the edges
inline constexpr double kNarrowBand = 1.0 / 16;
void kink_events(const RowPatch &i, std::span<const Point3> J, std::span<const Segment> occluder_edges, std::span<const Face> faces,
                 std::span<const Plane> known, std::vector<Plane> &out, std::vector<double> *widths = nullptr);

/// Convex parts of patch i cut along planes (both sides kept, parts of area at most kRelEps of
/// the patch's dropped), as regions whose fractions are their areas over the patch's: triangles
/// whole, quads cut across into nearly square ones, larger parts fanned.
std::vector<Region> regions_of(const RowPatch &i, std::vector<Polygon3> parts, std::span<const Plane> cuts);

/// Patch i cut along the planes, both sides kept.
std::vector<Region> pieces(const RowPatch &i, std::span<const Plane> cuts);

/// The part of patch i in front of `plane`, cut along the planes `cuts` and the contact's (if
/// any): f_j has no jump inside any piece and its singular points are corners.
std::vector<Region> front_pieces(const RowPatch &i, const Plane &plane, std::span<const Plane> cuts, const Contact *touch);

}  // namespace lambert::formfactor::hemisphere
