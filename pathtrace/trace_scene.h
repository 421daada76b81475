// The scene as the path tracer sees it: the patch mesh in an Embree RayScene (with linear
// motion when surfaces move over the shutter interval), materials per patch, and the lights,
// which are the emitting patches, chosen in proportion to their power.
//
// Motion: with a shutter interval and surfaces that have a velocity, patches move linearly
// (Embree motion blur) and every query carries its time; otherwise the scene is as at time 0.
//
// Obstruction-only surfaces block light and reflect none (they are black here, as they have no
// radiosity there). Patches are one-sided: a ray that reaches a patch from behind ends there.
#pragma once

#include "core/ray_scene.h"
#include "meshing/camera.h"
#include "meshing/patch_mesh.h"
#include "pathtrace/brdf.h"

#include <tbb/enumerable_thread_specific.h>

#include <memory>
#include <vector>

namespace lambert::pathtrace {

struct SurfacePoint {
    Point3 p{0.0};
    Normal3 n{0.0, 0.0, 1.0};
    std::uint32_t patch = kNoPatch;
};

struct LightSample {
    SurfacePoint point;
    double pdf_area = 0;  // of choosing this light and this point on it, per unit area
    RGB Le{0.0};          // radiance leaving the front side, E/π
};

class TraceScene {
  public:
    /// `mesh` must outlive the TraceScene.
    TraceScene(const PatchMesh &mesh, double shutter_open = 0, double shutter_close = 0);

    const PatchMesh &mesh() const { return mesh_; }
    const Phong &brdf(std::uint32_t patch) const { return brdf_[mesh_.patches[patch].surface]; }
    /// Radiance emitted from the front of the patch (E/π; zero for non-emitters).
    RGB Le(std::uint32_t patch) const { return Le_[mesh_.patches[patch].surface]; }
    double epsilon() const { return rays_.epsilon(); }
    /// Where a ray leaving x starts: x lifted by ε along its normal (see ray_scene.h).
    Point3 lifted(const SurfacePoint &x) const { return x.p + rays_.epsilon() * x.n; }

    /// The closest front- or back-facing hit of the ray leaving `from` (kNoPatch: the camera).
    bool intersect(const Point3 &origin, const Vector3 &direction, std::uint32_t from_patch, double time, SurfacePoint &hit) const;
    /// Whether the straight segment between two surface points is unblocked.
    bool visible(const SurfacePoint &a, const SurfacePoint &b, double time) const;

    bool has_lights() const { return !light_patch_.empty(); }
    /// A light chosen by power with u_select, a uniform point on it with u, at `time`.
    LightSample sample_light(double u_select, Point2 u, double time) const;
    /// Density per unit area with which sample_light returns a point of `patch`.
    double light_pdf(std::uint32_t patch) const;
    /// Σ of the lights' powers E·A (mean over channels), scene units.
    double total_power() const { return power_; }

    /// A uniform point on patch i at `time` (positions move with the surface's velocity).
    Point3 sample_patch(std::uint32_t patch, Point2 u, double time) const;
    Point3 moved(std::uint32_t patch, const Point3 &p_at_zero, double time) const;

    /// Rays traced so far (closest hits and shadow rays), over all threads.
    std::uint64_t rays_traced() const;
    void count_rays(std::uint64_t n) const { counters_.local() += n; }

  private:
    const PatchMesh &mesh_;
    std::vector<Point3> vertices_;  // per patch corner when surfaces move, else the mesh's
    std::vector<Vector3> velocities_;
    std::unique_ptr<RayScene> rays_ptr_;
    const RayScene &rays_;
    std::vector<Phong> brdf_;
    std::vector<RGB> Le_;
    std::vector<std::uint32_t> light_patch_;
    std::vector<double> light_cdf_;    // cumulative power, normalised to end at 1
    std::vector<double> light_pdf_;    // per patch: P(choose) / area (0 for non-lights)
    double power_ = 0;
    bool moving_ = false;
    mutable tbb::enumerable_thread_specific<std::uint64_t> counters_{0};

    static std::unique_ptr<RayScene> build(const PatchMesh &mesh, double open, double close, std::vector<Point3> &vertices,
                                           std::vector<Vector3> &velocities);
};

}  // namespace lambert::pathtrace
