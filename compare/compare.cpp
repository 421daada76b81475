#include "compare/compare.h"

#include "core/csv.h"
#include "core/error.h"
#include "core/image.h"
#include "core/output_file.h"
#include "core/ray_scene.h"
#include "meshing/patch_mesh.h"
#include "pathtrace/render.h"
#include "radiosity/render.h"

#include <nlohmann/json.hpp>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>

namespace lambert::compare {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr double kLuma[3] = {0.2126, 0.7152, 0.0722};  // Rec. 709 luminance weights

nlohmann::json rgb(const double v[3]) { return nlohmann::json::array({v[0], v[1], v[2]}); }
nlohmann::json rgb(const RGB &v) { return nlohmann::json::array({v.x, v.y, v.z}); }

/// Least-squares slope of log y against log x.
double log_log_slope(const std::vector<double> &x, const std::vector<double> &y) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
        if (!(x[k] > 0 && y[k] > 0)) continue;
        const double a = std::log(x[k]), b = std::log(y[k]);
        sx += a, sy += b, sxx += a * a, sxy += a * b, ++n;
    }
    if (n < 2) return std::nan("");
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

struct Level {
    double h = 0;
    int target_patches = 0;
    PatchMesh mesh;
    radiosity::Solution solution;  // B per radiating patch of `mesh`
    // The hierarchical solver's leaf elements and their B, for the image; its record.
    PatchMesh leaves;
    radiosity::Radiosity leaf_B;
    nlohmann::json hierarchical;
    // The stochastic solvers' standard errors of B (empty for the others) and their record.
    radiosity::Radiosity stderr_B;
    nlohmann::json stochastic;
    std::vector<pathtrace::PatchEstimate> estimates;
    double ff_seconds = 0, pt_seconds = 0;
};

/// The standard error of B_rad − B_pt for patch i, channel c: the estimate's, and a stochastic
/// solver's own where it has one (the two are independent).
double difference_stderr(const Level &L, std::size_t i, int c) {
    const double pt = L.estimates[i].stderr_[c];
    if (L.stderr_B.rows() == 0) return pt;
    return std::hypot(pt, L.stderr_B(static_cast<Eigen::Index>(i), c));
}

/// P(|T| ≤ 3) for Student's t with `dof` degrees of freedom (the normal's 0.9973 as dof → ∞):
/// the share of z-scores within 3σ that the noise alone gives when σ² is estimated from dof + 1
/// independent samples or batches.
double within_3sigma_expected(double dof) {
    if (!(dof > 0)) return 0;
    if (dof > 1e6) return 1 - 2 * boost::math::cdf(boost::math::complement(boost::math::normal_distribution<double>(), 3.0));
    return 1 - 2 * boost::math::cdf(boost::math::complement(boost::math::students_t_distribution<double>(dof), 3.0));
}

/// Per-patch comparison of one level: B_rad against the estimates ± the standard errors.
nlohmann::json patch_metrics(const Level &L, int worst_count, double expected_within) {
    double num = 0, noise = 0, den = 0, within = 0, z2 = 0;
    std::size_t count = 0;
    struct Worst {
        std::uint32_t id;
        double z;
    };
    std::vector<Worst> worst;
    const auto n = static_cast<std::uint32_t>(L.estimates.size());
    for (std::uint32_t i = 0; i < n; ++i) {
        const double A = L.mesh.patches[i].area;
        double zmax = 0;
        for (int c = 0; c < 3; ++c) {
            const double d = L.solution.B(i, c) - L.estimates[i].B[c], se = difference_stderr(L, i, c);
            num += A * d * d;
            noise += A * se * se;
            den += A * L.estimates[i].B[c] * L.estimates[i].B[c];
            const double z = se > 0 ? d / se : (std::abs(d) <= 1e-9 * std::abs(L.estimates[i].B[c]) ? 0.0 : HUGE_VAL);
            if (std::abs(z) <= 3) within += 1;
            if (std::isfinite(z)) z2 += z * z;
            ++count;
            if (std::abs(z) > std::abs(zmax)) zmax = z;
        }
        worst.push_back({i, zmax});
    }
    std::sort(worst.begin(), worst.end(), [](const Worst &a, const Worst &b) { return std::abs(a.z) > std::abs(b.z); });
    nlohmann::json j;
    j["h"] = L.h;
    j["patches"] = n;
    j["relative_rms_difference"] = std::sqrt(num / den);
    j["relative_rms_noise"] = std::sqrt(noise / den);
    j["relative_discretisation_error"] = std::sqrt(std::max(0.0, num - noise) / den);
    j["within_3sigma"] = within / static_cast<double>(count);
    j["within_3sigma_expected"] = expected_within;
    j["rms_z"] = std::sqrt(z2 / static_cast<double>(count));
    for (int k = 0; k < std::min<int>(worst_count, static_cast<int>(worst.size())); ++k) {
        const std::uint32_t i = worst[k].id;
        const Patch &p = L.mesh.patches[i];
        j["worst"].push_back({{"id", i}, {"surface", L.mesh.surfaces[p.surface].name},
                              {"centroid", {p.centroid.x, p.centroid.y, p.centroid.z}},
                              {"B_radiosity", {L.solution.B(i, 0), L.solution.B(i, 1), L.solution.B(i, 2)}},
                              {"B_pathtrace", rgb(L.estimates[i].B)},
                              {"stderr", {difference_stderr(L, i, 0), difference_stderr(L, i, 1), difference_stderr(L, i, 2)}},
                              {"z", worst[k].z}});
    }
    return j;
}

void write_patches_csv(const std::filesystem::path &path, const Level &L) {
    std::ostringstream csv;
    csv.precision(10);
    csv << "id,surface,area,cx,cy,cz,B_radiosity_r,B_radiosity_g,B_radiosity_b,B_pathtrace_r,B_pathtrace_g,B_pathtrace_b,"
           "stderr_r,stderr_g,stderr_b,z_r,z_g,z_b,stderr_radiosity_r,stderr_radiosity_g,stderr_radiosity_b\n";
    for (std::size_t i = 0; i < L.estimates.size(); ++i) {
        const Patch &p = L.mesh.patches[i];
        csv << i << "," << csv_field(L.mesh.surfaces[p.surface].name) << "," << p.area << "," << p.centroid.x << "," << p.centroid.y << ","
            << p.centroid.z;
        for (int c = 0; c < 3; ++c) csv << "," << L.solution.B(static_cast<Eigen::Index>(i), c);
        for (int c = 0; c < 3; ++c) csv << "," << L.estimates[i].B[c];
        for (int c = 0; c < 3; ++c) csv << "," << L.estimates[i].stderr_[c];
        for (int c = 0; c < 3; ++c) {
            const double se = difference_stderr(L, i, c);
            csv << "," << (se > 0 ? (L.solution.B(static_cast<Eigen::Index>(i), c) - L.estimates[i].B[c]) / se : 0.0);
        }
        for (int c = 0; c < 3; ++c) csv << "," << (L.stderr_B.rows() ? L.stderr_B(static_cast<Eigen::Index>(i), c) : 0.0);
        csv << "\n";
    }
    write_text_file(path, csv.str());
}

/// RMSE, relative MSE, mean signed difference with its 95% interval, share within 3σ, and the
/// maps for the report.
nlohmann::json image_metrics(const FilmResult &rad, const FilmResult &pt, const std::filesystem::path &dir) {
    // Each pixel's σ² comes from the batches: with noise alone its z follows Student's t with
    // batches − 1 degrees of freedom (the radiosity image's own variance, from as many batches,
    // can only add degrees of freedom: Welch's count is at least this).
    const int W = pt.image.width, H = pt.image.height;
    const std::size_t N = static_cast<std::size_t>(W) * H;
    double se[3] = {0, 0, 0}, sum_d[3] = {0, 0, 0}, var_sum[3] = {0, 0, 0}, ref2 = 0, d2_all = 0;
    std::size_t within = 0;
    std::vector<float> difference(N * 3), relative(N), zmap(N);
    double mean_Y = 0;
    for (std::size_t p = 0; p < N; ++p)
        for (int c = 0; c < 3; ++c) mean_Y += kLuma[c] * pt.image.pixels[p * 3 + c] / N;
    for (std::size_t p = 0; p < N; ++p) {
        double dY = 0, Y = 0, zmax = 0;
        bool has_sigma = false;
        for (int c = 0; c < 3; ++c) {
            const std::size_t k = p * 3 + c;
            const double d = double(rad.image.pixels[k]) - pt.image.pixels[k];
            const double var = double(pt.variance.pixels[k]) + (rad.variance.width ? double(rad.variance.pixels[k]) : 0.0);
            se[c] += d * d;
            sum_d[c] += d;
            var_sum[c] += var;
            d2_all += d * d;
            ref2 += double(pt.image.pixels[k]) * pt.image.pixels[k];
            const double sigma = std::sqrt(var);
            const bool ok = sigma > 0 ? std::abs(d) <= 3 * sigma : std::abs(d) <= 1e-6 * std::max(1.0, std::abs(double(pt.image.pixels[k])));
            within += ok ? 1 : 0;
            has_sigma |= sigma > 0;
            if (sigma > 0 && std::abs(d / sigma) > std::abs(zmax)) zmax = d / sigma;
            difference[k] = static_cast<float>(d);
            dY += kLuma[c] * d;
            Y += kLuma[c] * pt.image.pixels[k];
        }
        relative[p] = Y > 1e-3 * mean_Y ? static_cast<float>(std::abs(dY) / Y) : std::nanf("");
        zmap[p] = has_sigma ? static_cast<float>(zmax) : std::nanf("");  // NaN: nothing to compare (black in both)
    }
    write_npy(dir / "difference.npy", difference, {H, W, 3});
    write_npy(dir / "relative_error.npy", relative, {H, W});
    write_npy(dir / "zscore.npy", zmap, {H, W});
    double rmse[3], mean[3], ci[3];
    for (int c = 0; c < 3; ++c) {
        rmse[c] = std::sqrt(se[c] / N);
        mean[c] = sum_d[c] / N;
        ci[c] = 1.96 * std::sqrt(var_sum[c]) / N;  // the pixels' errors are independent (box filter) or nearly so
    }
    nlohmann::json j;
    j["pixels"] = N;
    j["rmse"] = rgb(rmse);
    j["rmse_all"] = std::sqrt(d2_all / (3.0 * N));
    j["relative_mse"] = d2_all / ref2;
    j["mean_signed_difference"] = rgb(mean);
    j["mean_signed_difference_ci95"] = rgb(ci);
    j["within_3sigma"] = static_cast<double>(within) / (3.0 * N);
    j["within_3sigma_expected"] = within_3sigma_expected(pt.batches - 1.0);
    j["note"] = "radiosity minus path tracer, radiance in W/(m²·sr); σ² = the path tracer's per-pixel variance plus the radiosity "
                "image's (pixel sampling only); within_3sigma counts pixel channels; within_3sigma_expected is what noise alone "
                "gives: P(|t| <= 3) for Student's t with batches - 1 degrees of freedom (discretisation error and bias lower the share)";
    return j;
}
}  // namespace

void write_npy(const std::filesystem::path &path, const std::vector<float> &data, const std::vector<int> &shape) {
    std::string dims;
    for (std::size_t k = 0; k < shape.size(); ++k) dims += std::to_string(shape[k]) + (shape.size() == 1 || k + 1 < shape.size() ? "," : "");
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + dims + "), }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    OutputFile out(path);
    {
        std::ofstream os(out.temp_path(), std::ios::binary);
        os.write("\x93NUMPY\x01\x00", 8);
        const auto len = static_cast<std::uint16_t>(header.size());
        const char len_bytes[2] = {static_cast<char>(len & 0xFF), static_cast<char>(len >> 8)};
        os.write(len_bytes, 2);
        os << header;
        os.write(reinterpret_cast<const char *>(data.data()), static_cast<std::streamsize>(data.size() * sizeof(float)));
        if (!os) throw InputError(path.string(), "cannot write");
    }
    out.commit();
}

double default_max_edge(const Scene &scene) {
    Point3 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (const Surface &s : scene.surfaces)
        for (const Polygon &p : s.faces)
            for (const Point3 &v : p.outer) lo = glm::min(lo, v), hi = glm::max(hi, v);
    return glm::length(hi - lo) / 16;
}

std::string run(const Scene &scene, const Options &o, const std::filesystem::path &dir, std::FILE *log) {
    const auto start = Clock::now();
    if (!scene.camera) throw InputError(scene.source, "the scene has no camera (expected a \"camera\" object): compare renders both images through it");
    if (!scene.has_emitter()) throw InputError(scene.source, "no surface emits light (expected a material with E > 0)");
    make_output_directory(dir);
    const Camera &camera = *scene.camera;
    const int W = o.width > 0 ? o.width : camera.width, H = o.height > 0 ? o.height : camera.height;
    auto say = [&](const char *fmt, auto... args) {
        if (log) std::fprintf(log, fmt, args...), std::fflush(log);
    };

    // Radiosity and per-patch path-traced estimates at every level of refinement.
    std::vector<Level> levels(static_cast<std::size_t>(std::max(1, o.levels)));
    for (std::size_t l = 0; l < levels.size(); ++l) {
        Level &L = levels[l];
        MeshingOptions m = o.mesh;
        if (m.max_edge > 0 && std::isfinite(m.max_edge)) m.max_edge = o.mesh.max_edge / std::pow(2.0, double(l));
        else if (m.target_patches > 0) m.target_patches = o.mesh.target_patches << (2 * l);
        L.h = m.max_edge;
        L.target_patches = m.target_patches;
        L.mesh = mesh_scene(scene, m);
        const std::string solver = o.solver.solver == "auto" ? radiosity::auto_solver(L.mesh.radiating_patches, "direct") : o.solver.solver;
        say("level %zu: %zu patches (h = %g), solver %s\n", l, L.mesh.patches.size(), L.h, solver.c_str());
        if (const std::string w = radiosity::slow_solver_warning(solver, radiosity::max_reflectance(L.mesh), o.solver.tol, o.solver.max_iterations,
                                                                 L.mesh.radiating_patches);
            !w.empty())
            std::fprintf(stderr, "%s: warning: level %zu: %s\n", scene.source.c_str(), l, w.c_str());
        const auto quads = L.mesh.index_quads();
        const RayScene rays(L.mesh.vertices, quads);
        if (solver == "hierarchical") {
            radiosity::HierarchicalSolution s = radiosity::solve_hierarchical(L.mesh, rays, o.hierarchical);
            L.hierarchical = radiosity::describe(s);
            L.solution = std::move(s.record);
            L.solution.B = std::move(s.patch_B);
            if (l + 1 == levels.size()) L.leaves = std::move(s.elements), L.leaf_B = std::move(s.B);
        } else if (radiosity::is_stochastic(solver)) {
            radiosity::StochasticOptions so = o.stochastic;
            so.method = solver;
            radiosity::StochasticSolution s = radiosity::solve_stochastic(L.mesh, rays, so);
            L.stochastic = radiosity::describe(s);
            L.stderr_B = std::move(s.stderr_B);
            L.solution = std::move(s.record);
            L.solution.B = std::move(s.B);
        } else {
            auto t = Clock::now();
            const formfactor::FormFactors F = formfactor::compute(L.mesh, rays, o.ff);
            L.ff_seconds = since(t);
            radiosity::Options so = o.solver;
            so.solver = solver;
            L.solution = radiosity::solve(radiosity::make_system(L.mesh, F), so);
        }
        if (!L.solution.converged) {
            char tol[32];
            std::snprintf(tol, sizeof tol, "%g", o.solver.tol);
            throw ResourceError("solver " + L.solution.solver + " did not converge at level " + std::to_string(l) +
                                (radiosity::is_stochastic(solver) ? std::string(" (--target-error missed, or ρ too close to 1)")
                                                                  : std::string(" (--tol ") + tol + " not reached in --max-iterations)") +
                                "; nothing written");
        }
        const pathtrace::TraceScene trace(L.mesh, camera.shutter_open, camera.shutter_close);
        pathtrace::PatchEstimateOptions po;
        po.integrator = o.integrator;
        po.samples = o.patch_samples;
        po.shutter_open = camera.shutter_open, po.shutter_close = camera.shutter_close;
        po.seed = o.seed, po.threads = o.threads, po.progress = o.progress;
        const auto t = Clock::now();
        L.estimates = pathtrace::patch_estimates(trace, po);
        L.pt_seconds = since(t);
    }

    // Both images of the finest level, same camera, film, filter, resolution and seed: radiosity
    // at its best (for the hierarchy, its leaf elements), the path tracer on the same geometry.
    const Level &shown = levels.back();
    const PatchMesh &shaded = shown.leaves.patches.empty() ? shown.mesh : shown.leaves;
    const radiosity::Radiosity &shaded_B = shown.leaves.patches.empty() ? shown.solution.B : shown.leaf_B;
    const auto quads = shaded.index_quads();
    const RayScene rays(shaded.vertices, quads);
    radiosity::RenderOptions rr;
    rr.spp = o.spp, rr.batches = o.batches, rr.width = W, rr.height = H, rr.filter = o.filter, rr.smooth = o.smooth;
    rr.seed = o.seed, rr.threads = o.threads, rr.progress = o.progress, rr.max_memory = o.ff.max_memory;
    const FilmResult rad = radiosity::render_solution(shaded, rays, camera, shaded_B, rr);
    const pathtrace::TraceScene trace(shown.mesh, camera.shutter_open, camera.shutter_close);
    pathtrace::RenderOptions pr;
    pr.integrator = o.integrator;
    pr.film.width = W, pr.film.height = H, pr.film.spp = o.spp, pr.film.batches = o.batches, pr.film.filter = o.filter;
    pr.film.seed = o.seed, pr.film.threads = o.threads, pr.film.progress = o.progress, pr.film.max_memory = o.ff.max_memory;
    const pathtrace::RenderResult pt = pathtrace::render(trace, camera, pr);
    write_image(dir / "radiosity.exr", with_variance_channels(rad));
    write_image(dir / "radiosity.png", rad.image);
    write_image(dir / "pathtrace.exr", with_variance_channels(pt.film));
    write_image(dir / "pathtrace.png", pt.film.image);
    write_patches_csv(dir / "patches.csv", shown);

    nlohmann::json j;
    j["scene"] = scene.source;
    j["scene_name"] = scene.name;
    j["settings"] = {{"width", W}, {"height", H}, {"spp", pt.film.spp}, {"batches", pt.film.batches},
                     {"filter", o.filter.type == Filter::Type::box ? "box" : "gaussian"}, {"filter_radius", o.filter.radius},
                     {"integrator", pathtrace::integrator_name(o.integrator.integrator)},
                     {"form_factor_method", formfactor::method_name(o.ff.method)}, {"form_factor_samples", o.ff.samples},
                     {"solver", shown.solution.solver}, {"tol", o.solver.tol}, {"shading", o.smooth ? "smooth" : "flat"},
                     {"patch_samples", o.patch_samples}, {"seed", o.seed}};
    j["files"] = {{"radiosity", "radiosity.png"}, {"pathtrace", "pathtrace.png"}, {"difference", "difference.npy"},
                  {"relative_error", "relative_error.npy"}, {"zscore", "zscore.npy"}, {"patches", "patches.csv"}};
    j["image"] = image_metrics(rad, pt.film, dir);
    // Where the integrator's error bars cannot hold (`path` with emitters touching receivers),
    // the z-scores and shares within 3σ cannot be read as a test: say so there and on stderr.
    if (const std::string w = pathtrace::variance_warning(o.integrator.integrator, shown.mesh); !w.empty()) {
        std::fprintf(stderr, "%s: warning: %s\n", scene.source.c_str(), w.c_str());
        j["error_bars_reliable"] = false;
        j["error_bars_note"] = w;
    } else {
        j["error_bars_reliable"] = true;
    }
    // Timings go to timings.json: everything else is the same bytes for any thread count.
    nlohmann::json timings;
    timings["render"] = {{"radiosity", rad.seconds}, {"pathtrace", pt.film.seconds}};
    for (const Level &L : levels)
        timings["levels"].push_back({{"form_factors", L.ff_seconds}, {"solve", L.solution.seconds}, {"patch_estimates", L.pt_seconds}});
    // A patch's σ² comes from its samples (and a stochastic solver's from its batches, fewer).
    auto patch_expected = [&](const Level &L) {
        const double dof = L.stderr_B.rows() ? std::min<double>(o.patch_samples, o.stochastic.batches) - 1 : o.patch_samples - 1.0;
        return within_3sigma_expected(dof);
    };
    j["patches"] = patch_metrics(shown, 10, patch_expected(shown));
    j["patches"]["level"] = levels.size() - 1;
    std::vector<double> hs, errs;
    for (const Level &L : levels) {
        nlohmann::json m = patch_metrics(L, 0, patch_expected(L));
        m.erase("worst");
        m["solver"] = L.solution.solver;
        if (!L.hierarchical.is_null()) m["hierarchical"] = L.hierarchical;
        if (!L.stochastic.is_null()) m["stochastic"] = L.stochastic;
        hs.push_back(L.h > 0 && std::isfinite(L.h) ? L.h : 1.0 / std::sqrt(double(L.mesh.patches.size())));
        errs.push_back(m["relative_discretisation_error"].get<double>());
        j["refinement"]["levels"].push_back(m);
    }
    j["refinement"]["slope"] = log_log_slope(hs, errs);
    j["refinement"]["note"] = "relative RMS over patches (area-weighted) and channels of B_radiosity − B_pathtrace; the noise is the "
                              "estimates' own standard error; discretisation = sqrt(difference² − noise²)";

    // The path tracer's convergence: spp doubling against a long reference (independent seeds).
    const int steps = std::max(2, o.convergence_steps);
    const int reference_spp = o.reference_spp > 0 ? o.reference_spp : 8 << (steps - 1);
    say("path tracer convergence: %d steps, reference at %d spp\n", steps, reference_spp);
    pathtrace::RenderOptions ref_options = pr;
    ref_options.film.spp = reference_spp;
    ref_options.film.batches = 16;
    ref_options.film.seed = o.seed + 1'000'003;
    const FilmResult reference = pathtrace::render(trace, camera, ref_options).film;
    double ref_var = 0;
    for (float v : reference.variance.pixels) ref_var += v;
    ref_var /= static_cast<double>(reference.variance.pixels.size());
    // Stratified pixel samples (as rendered) and independent ones: the first converges faster
    // than 1/√N where pixels cover edges, the second shows the plain Monte Carlo rate.
    for (const bool stratified : {true, false}) {
        std::vector<double> spps, rmses;
        const char *key = stratified ? "steps" : "independent_steps";
        for (int k = 0; k < steps; ++k) {
            pathtrace::RenderOptions step = pr;
            step.film.spp = 1 << k;
            step.film.batches = 1;
            step.film.stratified = stratified;
            step.film.seed = o.seed + 1'000'004 + static_cast<std::uint64_t>(k) + (stratified ? 0 : 100);
            step.film.progress = false;
            const FilmResult r = pathtrace::render(trace, camera, step).film;
            double mse = 0;
            for (std::size_t p = 0; p < r.image.pixels.size(); ++p) {
                const double d = double(r.image.pixels[p]) - reference.image.pixels[p];
                mse += d * d;
            }
            mse /= static_cast<double>(r.image.pixels.size());
            const double rmse = std::sqrt(std::max(mse - ref_var, 0.0));  // less the reference's own noise
            spps.push_back(1 << k);
            rmses.push_back(rmse);
            j["pathtracer_convergence"][key].push_back({{"spp", 1 << k}, {"rmse", rmse}});
            timings[std::string("convergence_") + key].push_back(r.seconds);
        }
        j["pathtracer_convergence"][stratified ? "slope" : "independent_slope"] = log_log_slope(spps, rmses);
    }
    j["pathtracer_convergence"]["reference_spp"] = reference_spp;
    timings["convergence_reference"] = reference.seconds;
    j["pathtracer_convergence"]["note"] = "RMSE over pixels and channels against the reference, less the reference's own variance; "
                                          "an unbiased Monte Carlo estimator with independent samples has slope −1/2, stratified pixel "
                                          "samples are steeper where pixels cover edges";
    timings["total"] = since(start);
    const std::string text = j.dump(2) + "\n";
    write_text_file(dir / "metrics.json", text);
    write_text_file(dir / "timings.json", nlohmann::json{{"seconds", timings}}.dump(2) + "\n");
    say("images: RMSE %.4g, relative MSE %.3g, %.1f%% of pixel values within 3 sigma (noise alone: %.2f%%); patches: %.1f%% within 3 "
        "sigma (noise alone: %.2f%%)\n",
        j["image"]["rmse_all"].get<double>(), j["image"]["relative_mse"].get<double>(), 100 * j["image"]["within_3sigma"].get<double>(),
        100 * j["image"]["within_3sigma_expected"].get<double>(), 100 * j["patches"]["within_3sigma"].get<double>(),
        100 * j["patches"]["within_3sigma_expected"].get<double>());
    for (const auto &m : j["refinement"]["levels"])
        say("  h = %g, %d patches: relative RMS difference %.4f (noise %.4f, discretisation %.4f)\n", m["h"].get<double>(),
            m["patches"].get<int>(), m["relative_rms_difference"].get<double>(), m["relative_rms_noise"].get<double>(),
            m["relative_discretisation_error"].get<double>());
    say("  path tracer RMSE slope against spp: %.3f stratified, %.3f independent (plain Monte Carlo: -0.5)\n",
        j["pathtracer_convergence"]["slope"].get<double>(), j["pathtracer_convergence"]["independent_slope"].get<double>());
    if (o.report) write_report(dir);
    return text;
}

}  // namespace lambert::compare
