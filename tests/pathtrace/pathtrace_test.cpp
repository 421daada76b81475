// The path tracer against closed forms and against itself: the furnace box (every pixel and
// every patch estimate), the four integrators on the Cornell box and on a glossy variant,
// camera and shutter identities, motion blur against the exact time coverage, the Gaussian
// filter's normalisation, stratified against independent pixel sampling, and determinism.
// Tolerances are 5σ from the estimators' own batch variances.
#include "meshing/patch_mesh.h"
#include "pathtrace/render.h"

#include <catch2/catch.hpp>

#include <limits>

using namespace lambert;
using namespace lambert::pathtrace;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Fixture {
    Scene scene;
    PatchMesh mesh;
    std::unique_ptr<TraceScene> trace;
    explicit Fixture(Scene s, double max_edge = kInf) : scene(std::move(s)), mesh(mesh_scene(scene, {.max_edge = max_edge})) {
        const Camera c = scene.camera.value_or(Camera{});
        trace = std::make_unique<TraceScene>(mesh, c.shutter_open, c.shutter_close);
    }
};

RenderOptions options(Integrator integrator, int w, int h, int spp, int batches, std::uint64_t seed = 1) {
    RenderOptions o;
    o.integrator.integrator = integrator;
    o.film.width = w, o.film.height = h, o.film.spp = spp, o.film.batches = batches;
    o.film.seed = seed;
    o.film.progress = false;
    return o;
}

const Integrator kAll[] = {Integrator::path, Integrator::path_mis, Integrator::naive, Integrator::bdpt};

/// Mean and variance of the mean over a block of pixels (box filter: pixels are independent).
std::pair<RGB, RGB> block(const FilmResult &r, int x0, int y0, int w, int h) {
    RGB sum(0.0), var(0.0);
    for (int y = y0; y < y0 + h; ++y)
        for (int x = x0; x < x0 + w; ++x)
            for (int c = 0; c < 3; ++c) sum[c] += r.image.at(x, y, c), var[c] += r.variance.at(x, y, c);
    const double n = static_cast<double>(w) * h;
    return {sum / n, var / (n * n)};
}

/// Every block of the images, and the whole image, agree within 5σ.
void require_agreement(const FilmResult &a, const FilmResult &b, int block_size) {
    for (int y = 0; y + block_size <= a.image.height; y += block_size)
        for (int x = 0; x + block_size <= a.image.width; x += block_size) {
            const auto [ma, va] = block(a, x, y, block_size, block_size);
            const auto [mb, vb] = block(b, x, y, block_size, block_size);
            for (int c = 0; c < 3; ++c) {
                INFO("block at (" << x << ", " << y << ") channel " << c << ": " << ma[c] << " vs " << mb[c]);
                REQUIRE(std::abs(ma[c] - mb[c]) <= 5 * std::sqrt(va[c] + vb[c]) + 1e-12);
            }
        }
    const auto [ma, va] = block(a, 0, 0, a.image.width, a.image.height);
    const auto [mb, vb] = block(b, 0, 0, b.image.width, b.image.height);
    for (int c = 0; c < 3; ++c) REQUIRE(std::abs(ma[c] - mb[c]) <= 5 * std::sqrt(va[c] + vb[c]));
}
}  // namespace

namespace {
/// The furnace's pixels against E/(π(1 − ρ)) = 2/π: the worst |error|/σ over the image.
void require_furnace_pixels(const Fixture &f, Integrator i) {
    const double exact = 1.0 / (kPi * (1 - 0.5));
    const FilmResult r = render(*f.trace, *f.scene.camera, options(i, 16, 16, 128, 32)).film;
    REQUIRE(r.variance.width == 16);
    int worst_x = 0, worst_y = 0;
    double worst = 0;
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            const double z = std::abs(r.image.at(x, y, 0) - exact) / std::sqrt(r.variance.at(x, y, 0));
            if (z > worst) worst = z, worst_x = x, worst_y = y;
        }
    INFO(integrator_name(i) << ": worst pixel (" << worst_x << ", " << worst_y << "): " << worst << " sigma");
    REQUIRE(worst < 5);
}
}  // namespace

// In the box, the lecture's `path` has no σ to test against: its light sample
// Le·cosθ·cosθ'/(r² pdf) at a point a distance a from an edge, toward the emitting face across
// it, has variance growing as 1/a², and path vertices land arbitrarily close to the edges, so
// every pixel's variance is infinite (the mean still converges, slowly). path-mis, naive and
// bdpt have bounded weights there. The faceted sphere is a furnace too (closed, uniform ρ and
// E) whose edges are nearly flat (7.5° between facets), which puts that divergence far out in
// the tail (its weight scales as sin⁴ of the angle): there all four are tested.
TEST_CASE("pathtrace: furnace box, every pixel is E/(pi (1 - rho)) within 5 sigma", "[pathtrace]") {
    Fixture f(load_scene("furnace_box"));
    for (const Integrator i : {Integrator::path_mis, Integrator::naive, Integrator::bdpt}) require_furnace_pixels(f, i);
}

TEST_CASE("pathtrace: furnace sphere, every pixel is E/(pi (1 - rho)) within 5 sigma, every integrator", "[pathtrace]") {
    Fixture f(load_scene("sphere_interior"));
    for (const Integrator i : kAll) require_furnace_pixels(f, i);
}

namespace {
void require_furnace_patches(const Fixture &f, Integrator i) {
    PatchEstimateOptions o;
    o.integrator.integrator = i;
    o.samples = 256;
    o.progress = false;
    const auto est = patch_estimates(*f.trace, o);
    REQUIRE(est.size() == f.mesh.radiating_patches);
    for (std::size_t p = 0; p < est.size(); ++p) {
        INFO(integrator_name(i) << " patch " << p << ": " << est[p].B.x << " ± " << est[p].stderr_.x);
        REQUIRE(est[p].stderr_.x > 0);
        REQUIRE(std::abs(est[p].B.x - 2.0) < 5 * est[p].stderr_.x);
    }
}
}  // namespace

// As for the pixels above: `path` only in the sphere.
TEST_CASE("pathtrace: furnace box, every patch estimate is E/(1 - rho) within 5 sigma", "[pathtrace]") {
    Fixture f(load_scene("furnace_box"), 0.5);
    for (const Integrator i : {Integrator::path_mis, Integrator::naive, Integrator::bdpt}) require_furnace_patches(f, i);
}

TEST_CASE("pathtrace: furnace sphere, every patch estimate is E/(1 - rho) within 5 sigma, every integrator", "[pathtrace]") {
    Scene sphere = load_scene("sphere_interior");
    Fixture f(sphere);
    for (const Integrator i : kAll) require_furnace_patches(f, i);
}

TEST_CASE("pathtrace: the four integrators agree on the Cornell box", "[pathtrace]") {
    Fixture f(load_scene("cornell"));
    const FilmResult reference = render(*f.trace, *f.scene.camera, options(Integrator::path_mis, 32, 32, 64, 16)).film;
    for (const Integrator i : {Integrator::path, Integrator::naive, Integrator::bdpt}) {
        INFO(integrator_name(i) << " against path-mis");
        require_agreement(render(*f.trace, *f.scene.camera, options(i, 32, 32, 64, 16, 2)).film, reference, 8);
    }
}

TEST_CASE("pathtrace: the four integrators agree on a glossy Cornell box", "[pathtrace]") {
    Scene s = load_scene("cornell");
    for (Surface &surface : s.surfaces) {
        if (surface.name == "floor" || surface.name == "tall_block") {
            surface.material.rho = RGB(0.2);
            surface.material.rho_s = RGB(0.6);
            surface.material.phong_exponent = 30;
        }
    }
    Fixture f(std::move(s));
    // naive finds the light's glossy reflection only when a sampled lobe direction hits the
    // light: a rare event, whose batch variance is trustworthy only once each batch has many
    // of them, hence its 16 times more samples.
    const FilmResult reference = render(*f.trace, *f.scene.camera, options(Integrator::path_mis, 32, 32, 64, 16)).film;
    for (const Integrator i : {Integrator::path, Integrator::naive, Integrator::bdpt}) {
        INFO(integrator_name(i) << " against path-mis");
        require_agreement(render(*f.trace, *f.scene.camera, options(i, 32, 32, i == Integrator::naive ? 1024 : 64, 16, 2)).film, reference, 8);
    }
}

TEST_CASE("pathtrace: a zero aperture is the pinhole, an open shutter on a static scene is no shutter", "[pathtrace]") {
    Fixture pinhole(load_scene("cornell"));
    const RenderOptions o = options(Integrator::path, 24, 24, 4, 2);
    const FilmResult a = render(*pinhole.trace, *pinhole.scene.camera, o).film;
    Camera lens = *pinhole.scene.camera;
    lens.aperture_radius = 0;
    lens.focus_distance = 300;  // ignored without an aperture
    REQUIRE(render(*pinhole.trace, lens, o).film.image.pixels == a.image.pixels);

    Scene shutter_scene = load_scene("cornell");
    shutter_scene.camera->shutter_open = 0;
    shutter_scene.camera->shutter_close = 1;
    Fixture shutter(std::move(shutter_scene));
    const FilmResult b = render(*shutter.trace, *shutter.scene.camera, o).film;
    REQUIRE(b.image.pixels == a.image.pixels);
    REQUIRE(b.variance.pixels == a.variance.pixels);
}

TEST_CASE("pathtrace: depth of field, a thin lens focused on a plane of emitters keeps its pixels", "[pathtrace]") {
    // A wall of emitters facing the camera, in focus: every lens point sees the same point of
    // the focal plane for a given film point, so the image equals the pinhole's up to noise.
    const std::string json = R"({
      "surfaces": [ { "name": "wall", "material": { "rho": 0, "E": 3.14159265358979 }, "type": "rectangle",
                      "corner": [-1, -1, 0], "edge1": [2, 0, 0], "edge2": [0, 2, 0] },
                    { "name": "patch", "material": { "rho": 0, "E": 6.28318530717959 }, "type": "rectangle",
                      "corner": [-0.3, -0.3, 0.0001], "edge1": [0.6, 0, 0], "edge2": [0, 0.6, 0] } ],
      "camera": { "position": [0, 0, 4], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 20, "resolution": [24, 24],
                  "aperture_radius": 0.2, "focus_distance": 4 } })";
    Fixture lens(parse_scene_json(json, "dof", "."));
    Camera pinhole_camera = *lens.scene.camera;
    pinhole_camera.aperture_radius = 0;
    const RenderOptions o = options(Integrator::path, 24, 24, 64, 16);
    const FilmResult a = render(*lens.trace, *lens.scene.camera, o).film;
    const FilmResult b = render(*lens.trace, pinhole_camera, o).film;
    require_agreement(a, b, 1);
    // Out of focus (focus far behind the wall), the bright patch's edge spreads: the pixel just
    // outside it now sees some of it.
    Camera blurred = *lens.scene.camera;
    blurred.focus_distance = 40;
    const FilmResult c = render(*lens.trace, blurred, o).film;
    double inside_edge = 0;
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x) inside_edge = std::max(inside_edge, std::abs(double(c.image.at(x, y, 0)) - b.image.at(x, y, 0)));
    REQUIRE(inside_edge > 0.2);
}

TEST_CASE("pathtrace: motion blur, a moving emitter covers each point for the exact fraction of the shutter", "[pathtrace]") {
    // A unit square of radiance 1 moves by +1 in x during the shutter [0, 1]: the point X of the
    // plane is covered for |[max(0, X − ½), min(1, X + ½)]| of the time, linear in X between the
    // kinks at X = −½, ½, 3/2, so a pixel between kinks averages to its centre's value.
    const std::string json = R"({
      "surfaces": [ { "name": "square", "material": { "rho": 0, "E": 3.14159265358979 }, "type": "rectangle",
                      "corner": [-0.5, -0.5, 0], "edge1": [1, 0, 0], "edge2": [0, 1, 0], "velocity": [1, 0, 0] } ],
      "camera": { "position": [0.5, 0, 10], "look_at": [0.5, 0, 0], "up": [0, 1, 0], "fov_y_deg": 14, "resolution": [48, 8],
                  "shutter": [0, 1] } })";
    Fixture f(parse_scene_json(json, "motion", "."));
    const FilmResult r = render(*f.trace, *f.scene.camera, options(Integrator::path, 48, 8, 256, 16)).film;
    const CameraModel camera(*f.scene.camera);
    int checked = 0;
    for (int x = 0; x < 48; ++x) {
        auto X_at = [&](double fx) {
            const CameraRay ray = camera.generate({fx, 4.0});
            return ray.origin.x + ray.direction.x * (-ray.origin.z / ray.direction.z);
        };
        const double lo = X_at(x), hi = X_at(x + 1), X = X_at(x + 0.5);
        bool kink = false;
        for (const double k : {-0.5, 0.5, 1.5}) kink |= (k - lo) * (k - hi) <= 0;
        if (kink) continue;
        const double exact = std::max(0.0, std::min(1.0, X + 0.5) - std::max(0.0, X - 0.5));
        for (int y = 3; y < 5; ++y) {  // rows inside the square's height (|y| < 0.31 < ½)
            INFO("pixel (" << x << ", " << y << "), X = " << X << ": " << r.image.at(x, y, 0) << " vs " << exact);
            REQUIRE(std::abs(r.image.at(x, y, 0) - exact) <= 5 * std::sqrt(r.variance.at(x, y, 0)) + 1e-6);
            ++checked;
        }
    }
    REQUIRE(checked > 40);
}

TEST_CASE("pathtrace: a Gaussian-filtered image of a constant scene is that constant", "[pathtrace]") {
    const std::string json = R"({
      "surfaces": [ { "name": "wall", "material": { "rho": 0, "E": 3.14159265358979 }, "type": "rectangle",
                      "corner": [-10, -10, 0], "edge1": [20, 0, 0], "edge2": [0, 20, 0] } ],
      "camera": { "position": [0, 0, 1], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 60, "resolution": [20, 12] } })";
    Fixture f(parse_scene_json(json, "constant", "."));
    RenderOptions o = options(Integrator::path, 20, 12, 9, 1);
    o.film.filter = make_filter("gaussian", 2.0, 0.8);
    const FilmResult r = render(*f.trace, *f.scene.camera, o).film;
    for (const float v : r.image.pixels) REQUIRE(v == Approx(1.0).epsilon(1e-6));
}

TEST_CASE("pathtrace: stratified pixel samples have lower variance than independent ones on edges", "[pathtrace]") {
    // A 5 × 5 grid of emitting squares seen directly: all the variance comes from where the
    // samples fall in the pixel. The mean per-pixel variance (from 8 batches of 4 × 4 samples)
    // is compared with its standard error over the pixels.
    std::string json = R"({ "surfaces": [)";
    for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j)
            json += std::string(i + j ? "," : "") + R"({ "name": "s)" + std::to_string(5 * i + j) +
                    R"(", "material": { "rho": 0, "E": 3.14159265358979 }, "type": "rectangle", "corner": [)" +
                    std::to_string(i - 2.3) + ", " + std::to_string(j - 2.3) + R"(, 0], "edge1": [0.6, 0, 0], "edge2": [0, 0.6, 0] })";
    json += R"(], "camera": { "position": [0, 0, 8], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 40, "resolution": [40, 40] } })";
    Fixture f(parse_scene_json(json, "grid", "."));
    auto mean_variance = [&](bool stratified) {
        RenderOptions o = options(Integrator::path, 40, 40, 128, 8);
        o.film.stratified = stratified;
        const FilmResult r = render(*f.trace, *f.scene.camera, o).film;
        double sum = 0, sum2 = 0;
        const double n = 40.0 * 40.0;
        for (int y = 0; y < 40; ++y)
            for (int x = 0; x < 40; ++x) sum += r.variance.at(x, y, 0), sum2 += r.variance.at(x, y, 0) * r.variance.at(x, y, 0);
        const double mean = sum / n;
        return std::pair{mean, std::sqrt((sum2 / n - mean * mean) / n)};
    };
    const auto [stratified, se_s] = mean_variance(true);
    const auto [independent, se_i] = mean_variance(false);
    INFO("mean pixel variance: stratified " << stratified << " ± " << se_s << ", independent " << independent << " ± " << se_i);
    REQUIRE(independent - stratified > 5 * std::sqrt(se_s * se_s + se_i * se_i));
}

TEST_CASE("pathtrace: the same seed gives the same image for 1 and 2 threads, and a pixel replays alone", "[pathtrace]") {
    Fixture f(load_scene("cornell"));
    for (const Integrator i : kAll) {
        RenderOptions o = options(i, 24, 24, 8, 2);
        o.film.threads = 1;
        const FilmResult one = render(*f.trace, *f.scene.camera, o).film;
        o.film.threads = 2;
        const FilmResult two = render(*f.trace, *f.scene.camera, o).film;
        INFO(integrator_name(i));
        REQUIRE(one.image.pixels == two.image.pixels);
        REQUIRE(one.variance.pixels == two.variance.pixels);
    }
    // One batch and a one-pixel box filter: the pixel is the mean of its own samples.
    RenderOptions o = options(Integrator::path_mis, 24, 24, 9, 1);
    const FilmResult r = render(*f.trace, *f.scene.camera, o).film;
    char text[1 << 14];
    std::FILE *out = fmemopen(text, sizeof text, "w");
    debug_pixel(*f.trace, *f.scene.camera, o, 11, 13, out);
    std::fclose(out);
    const std::string printed(text);
    INFO(printed);
    const auto at = printed.find("mean of the pixel's own samples: ");
    REQUIRE(at != std::string::npos);
    double mean[3];
    REQUIRE(std::sscanf(printed.c_str() + at, "mean of the pixel's own samples: %lf %lf %lf", &mean[0], &mean[1], &mean[2]) == 3);
    for (int c = 0; c < 3; ++c) REQUIRE(mean[c] == Approx(r.image.at(11, 13, c)).epsilon(1e-7));
}
