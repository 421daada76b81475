// The path tracer's two products: an image through the scene's camera (with per-pixel
// variance), and per-patch estimates of the average radiosity B_i that a radiosity solution
// is compared with, patch by patch.
#pragma once

#include "core/film.h"
#include "meshing/camera.h"
#include "pathtrace/integrator.h"

#include <cstdio>
#include <vector>

namespace lambert::pathtrace {

struct RenderOptions {
    IntegratorOptions integrator;
    FilmOptions film;  // width, height, spp, batches, filter, seed, threads, progress
};

struct RenderResult {
    FilmResult film;
    std::uint64_t rays = 0;
};

/// Every sample: film position and pixel strata from the film, a lens point and a shutter time
/// from its own Rng (seeded by seed, pixel and sample index), and the first light sample in a
/// permuted stratum of the pixel's batch.
RenderResult render(const TraceScene &scene, const Camera &camera, const RenderOptions &options);

/// Replays every sample of pixel (x, y) and prints them, their mean and standard error.
void debug_pixel(const TraceScene &scene, const Camera &camera, const RenderOptions &options, int x, int y, std::FILE *out);

struct PatchEstimate {
    RGB B{0.0};       // W/m²
    RGB stderr_{0.0};
};

struct PatchEstimateOptions {
    IntegratorOptions integrator;
    int samples = 256;  // points (with one incoming direction each) per patch
    double shutter_open = 0, shutter_close = 0;
    std::uint64_t seed = 0;
    int threads = 0;
    bool progress = true;
};

/// B_i = E_i + ρ_i·H for each radiating patch i, H the irradiance at points stratified over the
/// patch: H = (direct light by one light sample) + π·L_i along a cosine-distributed direction
/// with the direct emission left out (naive: π·L_i with it, and no light sample; path-mis and
/// bdpt: the direct light from both, weighed by MIS). Each patch
/// draws from Rng(seed, hash(i, k)) for its k-th point; standard errors from the samples'
/// variance. (For glossy patches this is the diffuse radiosity ρ_d·H, as radiosity models.)
std::vector<PatchEstimate> patch_estimates(const TraceScene &scene, const PatchEstimateOptions &options);

}  // namespace lambert::pathtrace
