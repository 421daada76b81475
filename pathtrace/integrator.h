// The integrators (`--integrator`): each estimates the radiance arriving along a ray, with
// radiance in W/(m²·sr) (a light of exitance E has Le = E/π).
//   path      the lecture's: one light sample on one light per bounce (chosen by power), then
//             the lecture's choice of interaction (diffuse, glossy, or absorption as Russian
//             roulette); emission that a bounce reaches is not counted again.
//   path-mis  light sampling and BRDF sampling combined by multiple importance sampling
//             (power heuristic), the BRDF sampled as a mixture of its lobes.
//   naive     no light sampling: emission counted where a path hits it. Independent of the
//             light sampler, for cross-checks.
//   bdpt      bidirectional path tracing with MIS (Veach & Guibas 1995) over every strategy,
//             light tracing (light subpaths joined to the camera, splatted) included.
// path-mis is the default: `path`'s light sample has infinite variance where an emitter touches
// a receiver that faces it, so its error bars cannot hold there (variance.cpp finds such places).
#pragma once

#include "core/film.h"
#include "core/rng.h"
#include "meshing/camera.h"
#include "pathtrace/trace_scene.h"

#include <optional>
#include <string>
#include <vector>

namespace lambert::pathtrace {

enum class Integrator { path, path_mis, naive, bdpt };
std::optional<Integrator> parse_integrator(const std::string &name);
std::string integrator_name(Integrator integrator);
std::vector<std::string> integrator_names();

struct IntegratorOptions {
    Integrator integrator = Integrator::path_mis;  // the default of pathtrace and compare: its error bars hold (variance.cpp)
    int max_depth = 0;  // > 0: at most this many bounces (biased); 0: until absorbed
};

/// Where a path starts: a camera ray, or a ray leaving a surface point (per-patch estimates).
struct PathStart {
    Point3 origin;
    Vector3 direction;
    double time = 0;
    std::uint32_t from_patch = kNoPatch;  // the patch the origin lies on (lifted by ε), if any
    /// false: leave out light that arrives straight from an emitter (the caller samples it).
    bool count_direct_emission = true;
    /// A stratified 2-D sample for the first light sample (the pixel's strata), if any.
    std::optional<Point2> light_u;
    /// The camera, when the start is a camera ray: bdpt then joins light subpaths to it and
    /// splats them onto the film.
    const CameraModel *camera = nullptr;
    SplatSink *splats = nullptr;
};

/// Hard limit on path length, a guard against surfaces that absorb nothing (ρ + ρ_s = 1).
inline constexpr int kMaxBounces = 1 << 16;

/// Whether a path that has made `bounces` bounces may make another (--max-depth, kMaxBounces).
inline bool depth_left(const IntegratorOptions &o, int bounces) {
    return bounces < kMaxBounces && (o.max_depth <= 0 || bounces < o.max_depth);
}
/// Veach's power heuristic (β = 2): the weight of the technique with density a against b.
inline double power_heuristic(double a, double b) { return a * a / (a * a + b * b); }

RGB incident_radiance(const TraceScene &scene, const IntegratorOptions &options, const PathStart &start, Rng &rng);

RGB radiance_path(const TraceScene &scene, const IntegratorOptions &options, const PathStart &start, Rng &rng);
RGB radiance_path_mis(const TraceScene &scene, const IntegratorOptions &options, const PathStart &start, Rng &rng);
RGB radiance_naive(const TraceScene &scene, const IntegratorOptions &options, const PathStart &start, Rng &rng);
RGB radiance_bdpt(const TraceScene &scene, const IntegratorOptions &options, const PathStart &start, Rng &rng);

/// One light sample for a surface point: the light's radiance times the geometry term over the
/// sample's pdf, with the cosine at the light; multiply by f·(nothing else) to shade.
/// Returns false when the sample contributes nothing (behind, blocked).
struct DirectSample {
    Vector3 wi{0.0};     // unit, from the point to the light
    RGB Le_G_over_pdf{0.0};  // Le · cos θ_light · cos θ_point / (r² · pdf_area)
    double pdf_solid_angle = 0;  // of the light sample, as seen from the point
};
/// A surface that emits (`emitter`) and one that reflects (`receiver`, indices into
/// mesh.surfaces; the same surface where it is curved) whose patches touch while facing each
/// other: there the light sample's Le cosθ cosθ' / (r² pdf) has infinite variance.
struct TouchingPair {
    std::uint32_t emitter = 0, receiver = 0;
};
/// Every such pair of the radiating patches, in surface order (a grid of the patches' boxes,
/// then exact distances between the convex patches within 10⁻⁹ of the scene's diagonal).
std::vector<TouchingPair> touching_emitters(const PatchMesh &mesh);
/// For an integrator whose error bars cannot hold on this mesh (`path`, where emitters touch
/// receivers that face them), the warning that says where and which integrator to use; empty
/// where they hold.
std::string variance_warning(Integrator integrator, const PatchMesh &mesh);

bool sample_direct(const TraceScene &scene, const SurfacePoint &x, double time, Point2 u, double u_select, DirectSample &out);

}  // namespace lambert::pathtrace
