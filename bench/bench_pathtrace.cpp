// The path tracer on the Cornell box.
//  1. Throughput at 512 × 512 for each integrator: camera samples per second, rays per second
//     (closest hits and shadow rays), and those rays per second over raw Embree throughput
//     measured in the same run on the same mesh (rtcIntersect1 and rtcOccluded1 on random
//     incoherent segments between surface points; their mean is the denominator), and over
//     the foundation benchmark's 10k-patch Cornell mesh for reference.
//  2. Time to a relative MSE of 1e-3 at 128 × 128 against a long path-mis reference:
//     relMSE = Σ_p (I_p − R_p)² / Σ_p R_p², over pixels and channels, minus the reference's own
//     share Σ_p Var(R_p) / Σ_p R_p² (estimated from its batches). spp doubles until the target
//     is passed; the time is interpolated on log-log axes between the last two runs.
// Usage: bench_pathtrace [--spp N] [--reference-spp N] [--json FILE]
#include "bench/ray_throughput.h"
#include "core/output_file.h"
#include "pathtrace/render.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

using namespace lambert;
using namespace lambert::pathtrace;

namespace {
pathtrace::RenderOptions options(Integrator i, int size, int spp, int batches) {
    pathtrace::RenderOptions o;
    o.integrator.integrator = i;
    o.film.width = o.film.height = size;
    o.film.spp = spp;
    o.film.batches = batches;
    o.film.progress = false;
    o.film.seed = 7;
    return o;
}

double embree_mean(const PatchMesh &mesh, int threads) {
    const auto quads = mesh.index_quads();
    const RayScene scene(mesh.vertices, quads);
    const auto segments = bench::random_segments(mesh, 2'000'000, 1);
    return 0.5 * (bench::intersect_throughput(scene, segments, threads).rays_per_second +
                  bench::occluded_throughput(scene, segments, threads).rays_per_second);
}

double rel_mse(const FilmResult &r, const FilmResult &ref) {
    double num = 0, den = 0, ref_var = 0;
    for (std::size_t k = 0; k < r.image.pixels.size(); ++k) {
        const double d = r.image.pixels[k] - ref.image.pixels[k];
        num += d * d;
        den += double(ref.image.pixels[k]) * ref.image.pixels[k];
        ref_var += ref.variance.pixels[k];
    }
    return (num - ref_var) / den;
}
}  // namespace

int main(int argc, char **argv) {
    int spp = 16, reference_spp = 4096;
    std::string json_path = "bench_pathtrace.json";
    for (int k = 1; k + 1 < argc; k += 2) {
        if (!std::strcmp(argv[k], "--spp")) spp = std::stoi(argv[k + 1]);
        else if (!std::strcmp(argv[k], "--reference-spp")) reference_spp = std::stoi(argv[k + 1]);
        else if (!std::strcmp(argv[k], "--json")) json_path = argv[k + 1];
        else {
            std::fprintf(stderr, "usage: bench_pathtrace [--spp N] [--reference-spp N] [--json FILE]\n");
            return 2;
        }
    }
    const Scene scene = load_scene("cornell");
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = std::numeric_limits<double>::infinity()});
    const TraceScene trace(mesh);
    const Camera &camera = *scene.camera;
    const int threads = 2;

    nlohmann::json out;
    out["scene"] = "cornell";
    out["patches"] = mesh.patches.size();
    const double embree_same = embree_mean(mesh, threads);
    const double embree_10k = embree_mean(mesh_scene(scene, {.target_patches = 10000}), threads);
    out["embree_rays_per_second"] = {{"same_mesh", embree_same}, {"cornell_10k", embree_10k}};
    std::printf("Cornell box, %zu patches; raw Embree (mean of rtcIntersect1 and rtcOccluded1, random segments, %d threads): "
                "%.2f M rays/s on this mesh, %.2f M rays/s at 10k patches\n\n",
                mesh.patches.size(), threads, embree_same * 1e-6, embree_10k * 1e-6);
    std::printf("512 x 512, %d spp\n%-9s %12s %14s %12s %12s %14s\n", spp, "", "seconds", "Msamples/s", "Mrays/s", "rays/sample",
                "/ raw Embree");
    for (const Integrator i : {Integrator::path, Integrator::path_mis, Integrator::naive, Integrator::bdpt}) {
        pathtrace::RenderOptions o = options(i, 512, spp, 4);
        o.film.threads = threads;
        const RenderResult r = render(trace, camera, o);
        const double samples = 512.0 * 512.0 * r.film.spp;
        const double rps = double(r.rays) / r.film.seconds;
        std::printf("%-9s %12.2f %14.3f %12.2f %12.2f %14.2f\n", integrator_name(i).c_str(), r.film.seconds, samples / r.film.seconds * 1e-6,
                    rps * 1e-6, double(r.rays) / samples, rps / embree_same);
        out["throughput"].push_back({{"integrator", integrator_name(i)}, {"width", 512}, {"spp", r.film.spp}, {"seconds", r.film.seconds},
                                     {"samples_per_second", samples / r.film.seconds}, {"rays_per_second", rps},
                                     {"ratio_to_embree", rps / embree_same}, {"ratio_to_embree_10k", rps / embree_10k}});
    }

    std::printf("\nreference: path-mis, 128 x 128, %d spp ...\n", reference_spp);
    pathtrace::RenderOptions ro = options(Integrator::path_mis, 128, reference_spp, 16);
    ro.film.seed = 12345;
    const FilmResult reference = render(trace, camera, ro).film;
    std::printf("  %.1f s\n", reference.seconds);
    const double target = 1e-3;
    std::printf("time to relative MSE %.0e at 128 x 128\n%-9s %8s %12s %12s\n", target, "", "spp", "relMSE", "seconds");
    for (const Integrator i : {Integrator::path, Integrator::path_mis, Integrator::naive, Integrator::bdpt}) {
        double last_t = 0, last_e = 0, reached = std::numeric_limits<double>::quiet_NaN();
        nlohmann::json runs = nlohmann::json::array();
        for (int n = 2; n <= 1 << 14; n *= 2) {
            pathtrace::RenderOptions o = options(i, 128, n, 2);
            o.film.seed = static_cast<std::uint64_t>(n);  // independent runs
            const FilmResult r = render(trace, camera, o).film;
            const double e = rel_mse(r, reference);
            std::printf("%-9s %8d %12.3e %12.3f\n", integrator_name(i).c_str(), n, e, r.seconds);
            runs.push_back({{"spp", n}, {"rel_mse", e}, {"seconds", r.seconds}});
            if (e <= target) {
                // log-log interpolation between the last two runs (MSE ∝ 1/t for an unbiased estimator)
                reached = last_e > 0 ? std::exp(std::log(last_t) + (std::log(target) - std::log(last_e)) *
                                                                       (std::log(r.seconds) - std::log(last_t)) / (std::log(e) - std::log(last_e)))
                                     : r.seconds;
                break;
            }
            last_t = r.seconds, last_e = e;
        }
        std::printf("%-9s reaches %.0e in %.2f s\n", integrator_name(i).c_str(), target, reached);
        out["time_to_rel_mse"].push_back({{"integrator", integrator_name(i)}, {"target", target}, {"seconds", reached}, {"runs", runs}});
    }
    write_text_file(json_path, out.dump(2) + "\n");
    std::printf("wrote %s\n", json_path.c_str());
    return 0;
}
