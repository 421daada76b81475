// RayScene: Embree 3 BVH over planar patches (quads, and triangles given as quads whose last
// vertex repeats the third), with closest-hit and occlusion queries that return patch ids.
// This header and ray_scene.cpp are the only places that know Embree.
//
// Motion blur: given per-vertex velocities and a shutter interval, the patches move linearly
// (vertex v at time t is v + t·velocity) and every query carries its time; Embree interpolates
// between the geometry at the shutter's open and close (two time steps, Embree's motion-blur
// geometry). Without motion, the time is ignored.
//
// Precision: Embree works in float32, so every query skips the first and last `epsilon()` of
// its segment, epsilon() = 1e-5 × the scene's bounding-box diagonal. That offset is not enough
// for grazing rays, whose float error along the ray grows as 1/sin(angle): a shadow ray that
// leaves patch i nearly in its plane, or arrives at patch j nearly in its plane, may "hit" i or
// j. A straight segment meets a planar patch at most once, so a segment from a point of patch i
// to a point of patch j can be blocked by neither: queries name those patches and hits on them
// are discarded (an Embree context filter). Callers lift such points off their patch by ε along
// its normal (so a grazing ray cannot hit a coplanar neighbour); an end whose patch is named is
// then not trimmed, so that a wall meeting the patch at a concave edge, closer than ε to a point
// sampled next to that edge, is still hit.
#pragma once

#include "core/math.h"

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>

namespace lambert {

inline constexpr std::uint32_t kNoPatch = 0xFFFFFFFFu;

/// A shadow-ray query: is the open segment (from, to) blocked? from_patch and to_patch, when
/// given, are the patches the ends lie on; hits on them are ignored.
struct Segment {
    Point3 from, to;
    std::uint32_t from_patch = kNoPatch, to_patch = kNoPatch;
    double time = 0;  // seconds, for moving geometry
};

/// A ray from a point of patch `from_patch` (whose hits are ignored); direction of unit length.
struct Ray {
    Point3 origin;
    Vector3 direction;
    std::uint32_t from_patch = kNoPatch;
    /// The caller's promise that the origin is lifted ε off from_patch along its normal and the
    /// direction leaves its front: the ray cannot meet from_patch (its t there is −ε/cos θ, and
    /// float error in t is ~10⁻⁷/cos θ of the scene's size, below ε/cos θ), so no hit needs
    /// discarding and RayScene spares the filter callback on every candidate hit. The ray is not
    /// trimmed either, as for any named from_patch.
    bool lifted = false;
    double time = 0;  // seconds, for moving geometry
};

/// Linear motion of the vertices over the shutter interval [open, close] (seconds).
struct Motion {
    std::span<const Vector3> vertex_velocity;  // empty: static; else one per vertex
    double open = 0, close = 0;
    bool moving() const;
};

struct Hit {
    std::uint32_t patch = kNoPatch;  // primitive id = patch id; kNoPatch: no hit
    double t = 0;                    // distance along the (unit) direction
    Point3 p{0.0};                   // origin + t·direction, in double precision
};

/// Visibility between points, as the estimators see it: Embree (RayScene) or brute force
/// (BruteForceVisibility) behind one interface. Batched, so that one virtual call covers
/// many rays. Both trim ε = 10⁻⁵ × the scene's diagonal from the ends of every query.
class Visibility {
  public:
    virtual ~Visibility() = default;
    /// out[k] = 1 when segments[k] is blocked by some patch, else 0.
    virtual void occluded(std::span<const Segment> segments, std::span<std::uint8_t> out) const = 0;
    /// out[k] = the closest hit of rays[k] (patch kNoPatch when it escapes).
    virtual void closest_hits(std::span<const Ray> rays, std::span<Hit> out) const = 0;
    /// ε: callers lift points off their patch by ε along its normal before querying, so that
    /// a grazing ray cannot hit a coplanar neighbour of its own patch.
    virtual double epsilon() const = 0;
};

class RayScene final : public Visibility {
  public:
    /// vertices: #V points; patches: #P index quads (a triangle repeats its third index).
    /// `vertices` are the positions at time 0.
    RayScene(std::span<const Point3> vertices, std::span<const std::array<std::uint32_t, 4>> patches,
             const Motion &motion = {});
    ~RayScene() override;
    RayScene(const RayScene &) = delete;
    RayScene &operator=(const RayScene &) = delete;

    /// Closest hit along origin + t·direction (direction of unit length), t ∈ (ε, t_max), not
    /// counting patch `ignore` (the one the origin lies on).
    std::optional<Hit> intersect(const Point3 &origin, const Vector3 &direction,
                                 double t_max = std::numeric_limits<double>::infinity(),
                                 std::uint32_t ignore = kNoPatch, double time = 0) const;
    /// Whether the segment (from, to) is blocked, ε trimmed from both ends, not counting the
    /// patches the ends lie on.
    bool occluded(const Point3 &from, const Point3 &to, std::uint32_t from_patch = kNoPatch,
                  std::uint32_t to_patch = kNoPatch, double time = 0) const;
    void occluded(std::span<const Segment> segments, std::span<std::uint8_t> out) const override;
    void closest_hits(std::span<const Ray> rays, std::span<Hit> out) const override;

    double epsilon() const override { return epsilon_; }
    std::size_t patch_count() const { return patch_count_; }

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    float embree_time(double seconds) const;
    /// Embree's single-precision coordinates: (p − center_) · scale_, the scene's bounding box
    /// centred on the origin with a unit diagonal, so that neither its place nor its size costs
    /// precision (a block in UTM coordinates, 5·10⁶ m out, would have 0.5 m float steps) or range
    /// (a scene 10¹⁹ across squares past float's largest, 10⁻²⁰ across below its smallest).
    Point3 center_{0.0};
    double scale_ = 1;
    double epsilon_ = 0;
    std::size_t patch_count_ = 0;
    double open_ = 0, inverse_duration_ = 0;  // time → Embree's [0, 1]
};

}  // namespace lambert
