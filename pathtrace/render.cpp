#include "pathtrace/render.h"

#include "core/frame.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/progress.h"
#include "core/sampling.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>

namespace lambert::pathtrace {

namespace {
RGB camera_sample(const TraceScene &scene, const CameraModel &camera, const IntegratorOptions &io, const FilmSample &s,
                  const BatchLayout &layout, Rng &rng) {
    const Point2 lens{rng.uniform(), rng.uniform()};
    const double time = rng.uniform();
    const CameraRay ray = camera.generate(s.film, lens, time);
    PathStart start;
    start.origin = ray.origin;
    start.direction = ray.direction;
    start.time = ray.time;
    start.light_u = warp::permuted_stratum(s.stratum, layout.nx, layout.ny, static_cast<std::uint32_t>(s.pixel_key), rng);
    start.camera = &camera;
    start.splats = s.splats;
    return incident_radiance(scene, io, start, rng);
}

FilmOptions with_camera(FilmOptions f, const Camera &camera, Integrator integrator) {
    if (f.width <= 0) f.width = camera.width;
    if (f.height <= 0) f.height = camera.height;
    f.splats = integrator == Integrator::bdpt;  // light tracing
    return f;
}

Camera resized(Camera camera, const FilmOptions &f) {
    camera.width = f.width;
    camera.height = f.height;
    return camera;
}
/// One estimate of the irradiance H at surface point x: the direct light by one light sample
/// (path: alone, the lecture's; path-mis and bdpt: weighed by MIS against the cosine-distributed
/// direction finding the light, which keeps the weights bounded next to an emitter's edge), and
/// π × the integrator's radiance along that direction without the direct emission (naive: with
/// it, and no light sample). `stratum` of k × k picks the light sample's cell, permuted by `key`.
RGB irradiance_sample(const TraceScene &scene, const IntegratorOptions &io, const SurfacePoint &x, double time,
                      std::optional<int> stratum, int k, std::uint64_t key, Rng &rng) {
    RGB H(0.0);
    const bool naive = io.integrator == Integrator::naive;
    const bool mis = io.integrator == Integrator::path_mis || io.integrator == Integrator::bdpt;
    if (!naive) {
        DirectSample ds;
        const Point2 ul = stratum ? warp::permuted_stratum(*stratum, k, k, static_cast<std::uint32_t>(key), rng)
                                  : Point2(rng.uniform(), rng.uniform());
        if (sample_direct(scene, x, time, ul, rng.uniform(), ds)) {  // ∫ Le cos dω
            const double cos_pdf = glm::dot(ds.wi, x.n) * kInvPi;
            H += ds.Le_G_over_pdf * (mis ? power_heuristic(ds.pdf_solid_angle, cos_pdf) : 1.0);
        }
    }
    PathStart start;
    start.origin = scene.lifted(x);
    start.direction = Frame::from_normal(x.n).to_world(warp::square_to_cosine_hemisphere({rng.uniform(), rng.uniform()}));
    start.time = time;
    start.from_patch = x.patch;
    start.count_direct_emission = naive;
    if (mis) {
        SurfacePoint y;
        if (scene.intersect(start.origin, start.direction, x.patch, time, y) && glm::dot(start.direction, y.n) < 0 &&
            scene.Le(y.patch) != RGB(0.0)) {
            const double r2 = glm::dot(y.p - x.p, y.p - x.p);
            const double light_pdf = scene.light_pdf(y.patch) * r2 / -glm::dot(start.direction, y.n);
            const double cos_pdf = glm::dot(start.direction, x.n) * kInvPi;
            H += kPi * scene.Le(y.patch) * power_heuristic(cos_pdf, light_pdf);
        }
    }
    return H + kPi * incident_radiance(scene, io, start, rng);  // ∫ L cos dω = π E[L] for cosine directions
}
}  // namespace

RenderResult render(const TraceScene &scene, const Camera &cam, const RenderOptions &o) {
    const FilmOptions film = with_camera(o.film, cam, o.integrator.integrator);
    const CameraModel camera(resized(cam, film));
    const BatchLayout layout = batch_layout(film);
    const std::uint64_t rays_before = scene.rays_traced();
    RenderResult r;
    r.film = render_film(film, [&](const FilmSample &s, Rng &rng) { return camera_sample(scene, camera, o.integrator, s, layout, rng); });
    r.rays = scene.rays_traced() - rays_before;
    return r;
}

void debug_pixel(const TraceScene &scene, const Camera &cam, const RenderOptions &o, int x, int y, std::FILE *out) {
    const FilmOptions film = with_camera(o.film, cam, o.integrator.integrator);
    const CameraModel camera(resized(cam, film));
    const BatchLayout layout = batch_layout(film);
    std::fprintf(out, "pixel (%d, %d), integrator %s, seed %llu: %d batches of %d samples (%d x %d strata)\n", x, y,
                 integrator_name(o.integrator.integrator).c_str(), static_cast<unsigned long long>(film.seed), std::max(1, film.batches),
                 layout.per_batch, layout.nx, layout.ny);
    std::fprintf(out, "%8s %6s %10s %10s %14s %14s %14s\n", "sample", "batch", "film_x", "film_y", "L_r", "L_g", "L_b");
    RGB sum(0.0), sum2(0.0);
    int n = 0;
    visit_pixel_samples(film, x, y, [&](const FilmSample &s, Rng &rng) {
        const RGB L = camera_sample(scene, camera, o.integrator, s, layout, rng);
        std::fprintf(out, "%8d %6d %10.6f %10.6f %14.8g %14.8g %14.8g\n", s.index, s.batch, s.film.x, s.film.y, L.x, L.y, L.z);
        sum += L, sum2 += L * L, ++n;
    });
    const RGB mean = sum / double(n);
    const RGB var = n > 1 ? (sum2 - double(n) * mean * mean) / double(n - 1) : RGB(0.0);
    const RGB se = glm::sqrt(glm::max(var, RGB(0.0)) / double(n));
    std::fprintf(out, "mean of the pixel's own samples: %.8g %.8g %.8g, standard error %.3g %.3g %.3g\n", mean.x, mean.y, mean.z, se.x,
                 se.y, se.z);
    std::fprintf(out, "(the image pixel is the filter-weighted mean over every pixel the filter reaches, batch by batch%s)\n",
                 film.splats ? ", plus the light subpaths of every pixel's samples splatted onto it (bdpt's light tracing), not replayed here" : "");
}

std::vector<PatchEstimate> patch_estimates(const TraceScene &scene, const PatchEstimateOptions &o) {
    const PatchMesh &mesh = scene.mesh();
    const std::uint32_t n = mesh.radiating_patches;
    std::vector<PatchEstimate> out(n);
    const int k = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(o.samples))));
    const int N = std::max(o.samples, 1);
    tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
    Progress progress("patch estimates", n, o.progress);
    progress.show_rate("samples", N);
    arena.execute([&] {
        tbb::parallel_for(std::uint32_t{0}, n, [&](std::uint32_t i) {
            check_interrupt();
            const Patch &P = mesh.patches[i];
            const Material &m = mesh.surfaces[P.surface].material;
            const bool obstruction = mesh.surfaces[P.surface].obstruction_only;
            const RGB E = obstruction ? RGB(0.0) : m.E, rho = obstruction ? RGB(0.0) : m.rho;
            RGB sum(0.0), sum2(0.0);
            for (int s = 0; s < N; ++s) {
                Rng rng(o.seed, hash(i, s));
                // Position in stratum s of a k × k grid over the patch (beyond k², uniform).
                Point2 u{rng.uniform(), rng.uniform()};
                if (s < k * k) u = {((s % k) + u.x) / k, ((s / k) + u.y) / k};
                const double time = o.shutter_open + rng.uniform() * (o.shutter_close - o.shutter_open);
                SurfacePoint x;
                x.p = scene.sample_patch(i, u, time);
                x.n = P.normal;
                x.patch = i;
                const RGB H = irradiance_sample(scene, o.integrator, x, time,
                                                s < k * k ? std::optional<int>(s) : std::nullopt, k, hash(o.seed, i), rng);
                const RGB B = E + rho * H;
                sum += B, sum2 += B * B;
            }
            const RGB mean = sum / double(N);
            const RGB var = N > 1 ? (sum2 - double(N) * mean * mean) / double(N - 1) : RGB(0.0);
            out[i].B = mean;
            out[i].stderr_ = glm::sqrt(glm::max(var, RGB(0.0)) / double(N));
            progress.advance();
        });
    });
    progress.finish();
    return out;
}

}  // namespace lambert::pathtrace
