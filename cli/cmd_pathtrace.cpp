// `lambert pathtrace SCENE [--spp N | --time SECONDS] [--integrator I] [--filter F] [--seed S]
//   [--threads T] -o image.exr`: renders the scene through its camera and writes image.exr
//   (R, G, B and the per-pixel variance of each as variance.R, variance.G, variance.B),
//   image.png (tone-mapped) and image.json (what was rendered, how long it took). With
//   --patch-estimates, also patches.csv beside them: each patch's B with its standard error.
#include "cli/commands.h"
#include "core/error.h"
#include "core/image.h"
#include "core/interrupt.h"
#include "core/output_file.h"
#include "pathtrace/render.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>

namespace lambert::cli {

namespace {
struct PathtraceOptions {
    std::string scene;
    MeshFlags mesh;
    std::string integrator = "path-mis";
    int spp = 64, batches = 8, max_depth = 0;
    double time_limit = 0;
    std::string filter = "box";
    double filter_radius = 0, filter_sigma = 0;
    std::uint64_t seed = 0;
    int threads = 0;
    std::vector<int> resolution, debug_pixel;
    bool patch_estimates = false, independent = false, keep_partial = false;
    int patch_samples = 256;
    double max_memory_gb = 0;
    std::string output;
    CommonOptions common;
};

std::filesystem::path beside(const std::filesystem::path &image, const std::string &extension) {
    std::filesystem::path p = image;
    return p.replace_extension(extension);
}

void run(const PathtraceOptions &o) {
    const auto start = std::chrono::steady_clock::now();
    const Scene scene = load_scene(o.scene);
    if (!scene.camera && !o.patch_estimates)
        throw InputError(scene.source, "the scene has no camera (expected a \"camera\" object; --patch-estimates works without one)");
    if (!scene.has_emitter()) throw InputError(scene.source, "no surface emits light (expected a material with E > 0): the image would be black");
    const std::filesystem::path image_path(o.output);
    if (o.output.empty() && o.debug_pixel.empty()) throw InputError("pathtrace", "expected -o image.exr (the output image)");
    if (o.debug_pixel.empty() && image_path.extension() != ".exr") throw InputError(o.output, "expected an .exr output name (image.png and image.json are written beside it)");
    const PatchMesh mesh = o.mesh.mesh(scene, o.common.quiet, o.max_memory_gb);
    const Camera camera = scene.camera.value_or(Camera{});
    const pathtrace::TraceScene trace(mesh, camera.shutter_open, camera.shutter_close);

    pathtrace::RenderOptions ro;
    ro.integrator.integrator = *pathtrace::parse_integrator(o.integrator);
    ro.integrator.max_depth = o.max_depth;
    FilmOptions &film = ro.film;
    film.width = o.resolution.empty() ? camera.width : o.resolution[0];
    film.height = o.resolution.empty() ? camera.height : o.resolution[1];
    film.spp = o.spp;
    film.batches = std::min(o.batches, o.spp);
    film.time_limit = o.time_limit;
    film.stratified = !o.independent;
    film.filter = make_filter(o.filter, o.filter_radius, o.filter_sigma);
    film.seed = o.seed;
    film.threads = o.threads;
    film.progress = !o.common.quiet;
    film.label = "pathtrace " + o.integrator;
    film.keep_partial = o.keep_partial;
    film.max_memory = static_cast<std::size_t>(o.max_memory_gb * 1e9);

    if (!o.debug_pixel.empty()) {
        const int x = o.debug_pixel[0], y = o.debug_pixel[1];
        if (x < 0 || y < 0 || x >= film.width || y >= film.height)
            throw InputError("--debug-pixel", "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") is outside the " +
                                                  std::to_string(film.width) + " × " + std::to_string(film.height) + " image");
        pathtrace::debug_pixel(trace, camera, ro, x, y, stdout);
        return;
    }

    // Where the integrator's error bars cannot hold on this scene (`path` where emitters touch
    // receivers), a warning (printed with --quiet too), and the outputs say so.
    const std::string unreliable = pathtrace::variance_warning(ro.integrator.integrator, mesh);
    if (!unreliable.empty()) std::fprintf(stderr, "%s: warning: %s\n", scene.source.c_str(), unreliable.c_str());

    // Timings go to their own file (image.timings.json): everything else is the same bytes for
    // any thread count.
    nlohmann::json j, timings;
    j["scene"] = scene.source;
    j["integrator"] = o.integrator;
    j["error_bars_reliable"] = unreliable.empty();
    if (!unreliable.empty()) j["error_bars_note"] = unreliable;
    j["seed"] = o.seed;
    j["max_depth"] = o.max_depth;
    if (scene.camera) {
        const pathtrace::RenderResult r = pathtrace::render(trace, camera, ro);
        if (r.film.partial) hold_interrupt_watchdog();  // writing what --keep-partial keeps
        Image out = with_variance_channels(r.film);
        const std::string partial = "interrupted: " + std::to_string(r.film.batches) + " of " + std::to_string(film.batches) + " batches";
        if (r.film.partial) out.attributes.emplace_back("lambert:partial", partial);
        if (!unreliable.empty()) out.attributes.emplace_back("lambert:variance", "unreliable: " + unreliable);
        write_image(image_path, out);
        write_image(beside(image_path, ".png"), r.film.image);
        const double samples = static_cast<double>(r.film.spp) * film.width * film.height;
        j["image"] = {{"width", film.width}, {"height", film.height}, {"spp", r.film.spp}, {"batches", r.film.batches},
                      {"filter", o.filter}, {"stratified", !o.independent}, {"variance_channels", out.channels == 6}};
        j["partial"] = r.film.partial;
        if (r.film.partial) j["partial_note"] = partial + " (--keep-partial)";
        j["rays"] = r.rays;
        timings["render"] = r.film.seconds;
        timings["samples_per_second"] = samples / r.film.seconds;
        timings["rays_per_second"] = static_cast<double>(r.rays) / r.film.seconds;
        if (!o.common.quiet)
            std::fprintf(stderr, "%s: %d x %d, %d spp (%d batches), %s: %.2f s, %.3g M samples/s, %.3g M rays/s\n", scene.source.c_str(),
                         film.width, film.height, r.film.spp, r.film.batches, o.integrator.c_str(), r.film.seconds, samples / r.film.seconds * 1e-6,
                         static_cast<double>(r.rays) / r.film.seconds * 1e-6);
        if (r.film.batches < 2 && !o.common.quiet)
            std::fprintf(stderr, "  note: one batch, so no per-pixel variance (use --batches 2 or more)\n");
    }
    if (o.patch_estimates) {
        pathtrace::PatchEstimateOptions po;
        po.integrator = ro.integrator;
        po.samples = o.patch_samples;
        po.shutter_open = camera.shutter_open;
        po.shutter_close = camera.shutter_close;
        po.seed = o.seed;
        po.threads = o.threads;
        po.progress = !o.common.quiet;
        const auto t0 = std::chrono::steady_clock::now();
        const auto estimates = pathtrace::patch_estimates(trace, po);
        timings["patch_estimates"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const std::filesystem::path csv = image_path.parent_path() / "patches.csv";
        write_text_file(csv, patch_table_csv(mesh, [&](std::size_t i) { return estimates[i].B; },
                                             [&](std::size_t i) { return estimates[i].stderr_; }));
        j["patch_estimates"] = {{"patches", estimates.size()}, {"samples_per_patch", o.patch_samples},
                                {"file", csv.filename().string()}};
    }
    timings["total"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    write_text_file(beside(image_path, ".json"), j.dump(2) + "\n");
    write_text_file(beside(image_path, ".timings.json"), nlohmann::json{{"seconds", timings}}.dump(2) + "\n");
    if (j.value("partial", false)) {
        std::fprintf(stderr, "%s: %s; wrote them (--keep-partial), marked \"partial\" in %s and lambert:partial in the EXR\n",
                     o.output.c_str(), j["partial_note"].get<std::string>().c_str(), beside(image_path, ".json").string().c_str());
        throw Interrupted();
    }
}
}  // namespace

void register_pathtrace(CLI::App &app) {
    auto o = std::make_shared<PathtraceOptions>();
    auto *cmd = app.add_subcommand("pathtrace", "Path-trace the scene through its camera (image with per-pixel variance; per-patch estimates)");
    cmd->add_option("scene", o->scene, "Built-in scene name or scene file")->required();
    cmd->add_option("--integrator", o->integrator,
                    "path-mis (default): light and BRDF sampling by MIS; path: the lecture's, one light sample per bounce, "
                    "Russian roulette (its error bars fail where emitters touch receivers: it warns); naive: no light sampling; "
                    "bdpt: bidirectional with MIS")
        ->check(CLI::IsMember(pathtrace::integrator_names()));
    auto *spp = cmd->add_option("--spp", o->spp, "Samples per pixel (default 64), stratified within each batch")->check(positive());
    auto *time = cmd->add_option("--time", o->time_limit, "Render batches until this many seconds have passed")->check(positive());
    spp->excludes(time);
    cmd->add_option("--batches", o->batches, "Independent batches, for the per-pixel variance (default 8; with --time: samples per batch = spp/batches)")
        ->check(positive());
    cmd->add_option("--max-depth", o->max_depth, "At most this many bounces (biased; default: until absorbed)")->check(non_negative());
    cmd->add_option("--filter", o->filter, "Reconstruction filter box (1 px, default) or gaussian")->check(CLI::IsMember({"box", "gaussian"}));
    cmd->add_option("--filter-radius", o->filter_radius, "Filter radius in pixels (box 0.5, gaussian 1.5)")->check(filter_width());
    cmd->add_option("--filter-sigma", o->filter_sigma, "Gaussian filter σ in pixels (0.5)")->check(filter_width());
    cmd->add_option("--max-memory", o->max_memory_gb, "Memory budget in GB (default: 80% of what is available)")->check(positive());
    cmd->add_flag("--keep-partial", o->keep_partial,
                  "On Ctrl-C or SIGTERM, write the batches done (marked partial) instead of nothing; the exit status is still 130");
    cmd->add_flag("--independent", o->independent, "Independent uniform pixel samples instead of stratified ones (for comparison)");
    cmd->add_option("--seed", o->seed, "Random seed (default 0)")->check(non_negative());
    cmd->add_option("--threads", o->threads, "Threads (default: all cores)")->transform(thread_count());
    cmd->add_option("--resolution", o->resolution, "Image size W H (default: the camera's)")->expected(2)->check(positive());
    cmd->add_option("--debug-pixel", o->debug_pixel, "Replay the samples of pixel x,y and print them (no files written)")
        ->expected(2)->delimiter(',')->check(non_negative());
    cmd->add_flag("--patch-estimates", o->patch_estimates, "Also estimate every patch's B with its standard error: patches.csv beside the image");
    cmd->add_option("--patch-samples", o->patch_samples, "Points per patch for --patch-estimates (default 256)")->check(positive());
    add_mesh_flags(*cmd, o->mesh, " (for --patch-estimates; default: faces as they are)");
    cmd->add_option("-o,--output", o->output, "Output image, .exr (image.png and image.json are written beside it); required unless --debug-pixel");
    add_common(*cmd, o->common);
    cmd->callback([o] { run(*o); });
}

}  // namespace lambert::cli
