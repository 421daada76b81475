// The computations of the module `lambert._lambert`: form factors, radiosity (matrix, hierarchical
// and stochastic solvers), the path tracer, the radiosity renderer and the comparison. Each takes
// the patches (or scene) and a dict of options that lambert/__init__.py fills with every key,
// and makes the library calls the CLI's command makes for the same flags.
#include "python/bindings.h"

#include "compare/compare.h"
#include "core/error.h"
#include "core/memory.h"
#include "formfactor/formfactor.h"
#include "pathtrace/render.h"
#include "pathtrace/trace_scene.h"
#include "radiosity/hierarchical.h"
#include "radiosity/radiosity.h"
#include "radiosity/render.h"
#include "radiosity/stochastic.h"

#include <nlohmann/json.hpp>
#include <pybind11/stl.h>

#include <cstdio>

namespace lambert::python {

namespace {

template <class T>
T get(const py::dict &o, const char *key) {
    return o[key].cast<T>();
}

formfactor::Options ff_options(const py::dict &o, const std::string &scene_source, bool surfaces) {
    formfactor::Options f;
    const auto method = get<std::string>(o, "method");
    if (method.empty()) {
        f.method = formfactor::default_method(surfaces, scene_source);
    } else {
        const auto m = formfactor::parse_method(method);
        if (!m) throw InputError("method", "'" + method + "' is not one of hybrid, pairs, rays, adaptive, hemisphere");
        f.method = *m;
    }
    f.samples = get<int>(o, "samples");
    f.tolerance = get<double>(o, "tolerance");
    f.seed = get<std::uint64_t>(o, "seed");
    f.threads = get<int>(o, "threads");
    const auto storage = get<std::string>(o, "storage");
    if (storage != "auto" && storage != "dense" && storage != "sparse") throw InputError("storage", "expected auto, dense or sparse");
    f.storage = storage == "dense" ? formfactor::Storage::dense : storage == "sparse" ? formfactor::Storage::sparse : formfactor::Storage::automatic;
    f.max_memory = static_cast<std::size_t>(get<double>(o, "max_memory") * 1e9);
    f.progress = get<bool>(o, "progress");
    return f;
}

py::object json_to_python(const nlohmann::json &j) { return py::module_::import("json").attr("loads")(j.dump()); }

py::array_t<double> radiosity_array(const radiosity::Radiosity &B) {
    return matrix(B.rows(), 3, [&](py::ssize_t i, py::ssize_t c) { return B(i, c); });
}

py::dict balance_dict(const radiosity::EnergyBalance &b) {
    auto t = [](const RGB &v) { return py::make_tuple(v.x, v.y, v.z); };
    return py::dict(py::arg("emitted") = t(b.emitted), py::arg("absorbed") = t(b.absorbed), py::arg("escaped") = t(b.escaped));
}

/// F as CSR arrays (indptr, indices, F, E) of the stored entries, in row order.
py::dict csr(const formfactor::FormFactors &F) {
    const auto n = static_cast<py::ssize_t>(F.size());
    std::vector<std::int64_t> indptr(F.size() + 1, 0);
    std::vector<std::int32_t> indices;
    std::vector<double> values, errors;
    indices.reserve(F.nonzeros());
    values.reserve(F.nonzeros());
    errors.reserve(F.nonzeros());
    for (std::size_t i = 0; i < F.size(); ++i) {
        F.for_each_in_row(i, [&](std::size_t j, double f, double e) {
            indices.push_back(static_cast<std::int32_t>(j));
            values.push_back(f);
            errors.push_back(e);
        });
        indptr[i + 1] = static_cast<std::int64_t>(indices.size());
    }
    return py::dict(py::arg("n") = n, py::arg("indptr") = py::array_t<std::int64_t>(static_cast<py::ssize_t>(indptr.size()), indptr.data()),
                    py::arg("indices") = py::array_t<std::int32_t>(static_cast<py::ssize_t>(indices.size()), indices.data()),
                    py::arg("F") = py::array_t<double>(static_cast<py::ssize_t>(values.size()), values.data()),
                    py::arg("E") = py::array_t<double>(static_cast<py::ssize_t>(errors.size()), errors.data()),
                    py::arg("errors") = F.errors == formfactor::Errors::standard ? "standard" : "estimate");
}

py::dict diagnostics_dict(const formfactor::Diagnostics &d) {
    return py::dict(py::arg("reciprocity_max") = d.reciprocity_max, py::arg("reciprocity_mean") = d.reciprocity_mean,
                    py::arg("reciprocity_absolute_max") = d.reciprocity_absolute_max, py::arg("row_sum_min") = d.row_sum_min,
                    py::arg("row_sum_max") = d.row_sum_max, py::arg("row_sum_mean") = d.row_sum_mean,
                    py::arg("pairs_checked") = d.pairs_checked, py::arg("pairs_one_sided") = d.pairs_one_sided);
}

/// lambert formfactor: the patch matrix, or with `surfaces` the surface matrix.
py::dict form_factors(const PyPatches &p, const py::dict &o) {
    const bool surfaces = get<bool>(o, "surfaces"), every_row = get<bool>(o, "every_row");
    const formfactor::Options options = ff_options(o, p.scene->source, surfaces);
    const auto reciprocity = get<std::string>(o, "reciprocity"), closure = get<std::string>(o, "closure");
    if (reciprocity != "none" && reciprocity != "average") throw InputError("reciprocity", "expected 'none' or 'average'");
    if (closure != "none" && closure != "scale") throw InputError("closure", "expected 'none' or 'scale'");
    const bool corrections_asked = reciprocity != "none" || closure != "none";
    struct Result {
        formfactor::SurfaceRun run;
        formfactor::Diagnostics diagnostics;
        std::string corrections, warning;
    };
    Result r = interruptible([&] {
        Result done;
        if (surfaces && !corrections_asked) done.run = formfactor::compute_surfaces(*p.mesh, p.rays(), options, every_row);
        else done.run.F = formfactor::compute(*p.mesh, p.rays(), options);
        done.diagnostics = formfactor::diagnose(done.run.F, *p.mesh, done.run.enclosure);
        done.corrections = formfactor::correct(done.run.F, *p.mesh, reciprocity == "average", closure == "scale", done.warning);
        if (surfaces && corrections_asked) done.run.S = formfactor::aggregate_surfaces(done.run.F, *p.mesh);
        return done;
    });
    py::dict out;
    out["method"] = formfactor::method_name(options.method);
    out["diagnostics"] = diagnostics_dict(r.diagnostics);
    out["corrections"] = r.corrections;
    out["warning"] = r.warning;
    out["enclosure"] = r.run.enclosure < 0 ? py::object(py::none()) : py::object(py::str(p.mesh->surfaces[static_cast<std::size_t>(r.run.enclosure)].name));
    if (surfaces) {
        const formfactor::SurfaceMatrix &S = r.run.S;
        const auto k = static_cast<py::ssize_t>(S.names.size());
        out["names"] = S.names;
        out["areas"] = py::array_t<double>(k, S.areas.data());
        out["F"] = matrix(k, k, [&](py::ssize_t i, py::ssize_t j) { return S.F(i, j); });
        out["E"] = matrix(k, k, [&](py::ssize_t i, py::ssize_t j) { return S.E(i, j); });
        out["errors"] = r.run.F.errors == formfactor::Errors::standard ? "standard" : "estimate";
    } else {
        out["matrix"] = csr(r.run.F);
    }
    return out;
}

/// A SciPy CSR matrix's arrays as form factors of the mesh (lambert radiosity --ff).
formfactor::FormFactors given_matrix(const PyPatches &p, const py::dict &m, double row_tolerance) {
    const auto n = m["n"].cast<std::int64_t>();
    const auto indptr = m["indptr"].cast<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>>();
    const auto indices = m["indices"].cast<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>>();
    const auto data = m["data"].cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
    if (indptr.size() != n + 1 || indices.size() != data.size() || indptr.at(n) != data.size())
        throw InputError("F", "expected a CSR matrix (indptr of n + 1 entries, as many indices as values)");
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<std::size_t>(data.size()));
    for (std::int64_t i = 0; i < n; ++i)
        for (std::int64_t k = indptr.at(i); k < indptr.at(i + 1); ++k) {
            const std::int64_t j = indices.at(k);
            if (j < 0 || j >= n) throw InputError("F", "column index " + std::to_string(j) + " in row " + std::to_string(i) + " is outside the matrix");
            triplets.emplace_back(static_cast<int>(i), static_cast<int>(j), data.at(k));
        }
    Eigen::SparseMatrix<double, Eigen::RowMajor> M(n, n);
    M.setFromTriplets(triplets.begin(), triplets.end());
    return formfactor::from_matrix(std::move(M), p.mesh->radiating_patches, "F", row_tolerance);
}

radiosity::HierarchicalOptions hierarchical_options(const py::dict &o) {
    radiosity::HierarchicalOptions h;
    h.epsilon = get<double>(o, "epsilon");
    h.min_area = get<double>(o, "min_area");
    h.tol = get<double>(o, "tol");
    h.max_iterations = get<int>(o, "max_iterations");
    h.max_passes = get<int>(o, "max_passes");
    h.seed = get<std::uint64_t>(o, "seed");
    h.threads = get<int>(o, "threads");
    h.progress = get<bool>(o, "progress");
    h.max_memory = static_cast<std::size_t>(get<double>(o, "max_memory") * 1e9);
    return h;
}

radiosity::StochasticOptions stochastic_options(const py::dict &o, const std::string &solver) {
    radiosity::StochasticOptions s;
    s.method = solver;
    s.rays = get<std::uint64_t>(o, "rays");
    s.target_error = get<double>(o, "target_error");
    s.batches = get<int>(o, "ray_batches");
    s.max_batches = get<int>(o, "max_batches");
    s.seed = get<std::uint64_t>(o, "seed");
    s.threads = get<int>(o, "threads");
    s.progress = get<bool>(o, "progress");
    return s;
}

/// lambert radiosity: B per radiating patch and the solution's record.
py::dict solve_radiosity(const PyPatches &p, const py::object &given, const py::dict &o) {
    const Scene &scene = *p.scene;
    const PatchMesh &mesh = *p.mesh;
    if (!scene.has_emitter())
        throw InputError(scene.source, "no surface emits light (expected a material with E > 0): radiosity would be zero everywhere");
    std::string solver = get<std::string>(o, "solver");
    const std::size_t n = mesh.radiating_patches;
    if (solver == "auto") solver = !given.is_none() ? "direct" : radiosity::auto_solver(n, "direct");
    const double tol = get<double>(o, "tol");
    const int max_iterations = get<int>(o, "max_iterations");
    const double m2 = scene.meters_per_unit * scene.meters_per_unit;
    py::dict out;
    out["solver"] = solver;
    out["warning"] = radiosity::slow_solver_warning(solver, radiosity::max_reflectance(mesh), tol, max_iterations, n);

    if (solver == "hierarchical") {
        if (!given.is_none()) throw InputError("F", "solver hierarchical builds its own links and uses no form-factor matrix");
        const auto h = hierarchical_options(o);
        auto s = std::make_shared<radiosity::HierarchicalSolution>(interruptible([&] { return radiosity::solve_hierarchical(mesh, p.rays(), h); }));
        out["B"] = radiosity_array(s->patch_B);
        out["converged"] = s->record.converged;
        out["iterations"] = s->record.iterations;
        out["residuals"] = s->record.residuals;
        out["seconds"] = s->record.seconds;
        out["energy_balance_watts"] = balance_dict(radiosity::energy_balance(*s, m2));
        out["hierarchical"] = json_to_python(radiosity::describe(*s));
        out["element_B"] = radiosity_array(s->B);
        out["element_patch"] = py::array_t<std::uint32_t>(static_cast<py::ssize_t>(s->element_patch.size()), s->element_patch.data());
        auto elements = std::make_shared<PyPatches>();
        elements->scene = p.scene;
        elements->mesh = std::shared_ptr<const PatchMesh>(s, &s->elements);  // shares the solution's memory
        out["elements"] = elements;
        return out;
    }
    if (radiosity::is_stochastic(solver)) {
        if (!given.is_none()) throw InputError("F", "solver " + solver + " shoots rays and uses no form-factor matrix");
        const auto so = stochastic_options(o, solver);
        const radiosity::StochasticSolution s = interruptible([&] { return radiosity::solve_stochastic(mesh, p.rays(), so); });
        out["B"] = radiosity_array(s.B);
        out["stderr"] = radiosity_array(s.stderr_B);
        out["converged"] = s.record.converged;
        out["iterations"] = s.record.iterations;
        out["residuals"] = s.record.residuals;
        out["seconds"] = s.record.seconds;
        out["energy_balance_watts"] = balance_dict(radiosity::energy_balance(s, mesh, m2));
        out["stochastic"] = json_to_python(radiosity::describe(s));
        return out;
    }
    bool known = false;
    for (const radiosity::SolverInfo &info : radiosity::solvers()) known = known || solver == info.name;
    if (!known) throw InputError("solver", "'" + solver + "' is not a solver (see lambert.solvers())");
    std::optional<formfactor::FormFactors> F;
    if (!given.is_none()) F = given_matrix(p, given.cast<py::dict>(), get<double>(o, "ff_row_tolerance"));
    const formfactor::Options ff = ff_options(o, p.scene->source, false);
    if (!F) {
        const double bytes = (solver == "direct" ? 3.0 : 2.0) * double(n) * double(n) * sizeof(double);
        const std::size_t budget = memory_budget(ff.max_memory);
        if (bytes > double(budget))
            throw ResourceError("the dense path for " + std::to_string(n) + " patches (F, its errors" + (solver == "direct" ? ", the LU" : "") +
                                ") needs " + format_bytes(bytes) + ", more than the " + format_bytes(double(budget)) +
                                " budget; use solver='hierarchical' (no matrix), fewer patches, or max_memory");
    }
    const auto reciprocity = get<std::string>(o, "reciprocity"), closure = get<std::string>(o, "closure");
    radiosity::Options ro;
    ro.solver = solver;
    ro.tol = tol;
    ro.max_iterations = max_iterations;
    ro.max_shots = get<int>(o, "max_shots");
    ro.unshot_fraction = get<double>(o, "unshot");
    struct Result {
        radiosity::Solution solution;
        radiosity::EnergyBalance balance;
        std::string warning;
        double ff_seconds = 0;
    };
    const Result r = interruptible([&] {
        Result done;
        const auto start = std::chrono::steady_clock::now();
        if (!F) {
            F = formfactor::compute(mesh, p.rays(), ff);
            formfactor::correct(*F, mesh, reciprocity == "average", closure == "scale", done.warning);
        }
        done.ff_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const radiosity::System system = radiosity::make_system(mesh, *F);
        done.solution = radiosity::solve(system, ro);
        done.balance = radiosity::energy_balance(system, done.solution.B, m2);
        return done;
    });
    if (!r.warning.empty()) out["warning"] = r.warning;
    out["B"] = radiosity_array(r.solution.B);
    out["converged"] = r.solution.converged;
    out["iterations"] = r.solution.iterations;
    out["residuals"] = r.solution.residuals;
    out["seconds"] = r.solution.seconds;
    out["form_factor_seconds"] = r.ff_seconds;
    out["energy_balance_watts"] = balance_dict(r.balance);
    return out;
}

Filter filter_of(const py::dict &o) {
    const auto name = get<std::string>(o, "filter");
    if (name != "box" && name != "gaussian") throw InputError("filter", "expected 'box' or 'gaussian'");
    for (const char *key : {"filter_radius", "filter_sigma"}) {
        const double w = get<double>(o, key);
        if (w != 0 && !(w > 0 && w <= 64)) throw InputError(key, "expected a width in (0, 64] pixels");
    }
    return make_filter(name, get<double>(o, "filter_radius"), get<double>(o, "filter_sigma"));
}

/// The image and its variance as (H, W, 3) float32 arrays (the variance None with one batch).
py::tuple image_arrays(const FilmResult &film) {
    auto array = [](const Image &image) -> py::object {
        if (image.pixels.empty()) return py::none();
        py::array_t<float> a({static_cast<py::ssize_t>(image.height), static_cast<py::ssize_t>(image.width), static_cast<py::ssize_t>(image.channels)});
        std::copy(image.pixels.begin(), image.pixels.end(), a.mutable_data());
        return a;
    };
    return py::make_tuple(array(film.image), array(film.variance));
}

/// lambert pathtrace: the image through the scene's camera, and with patch_estimates each
/// radiating patch's B with its standard error.
py::dict path_trace(const PyPatches &p, const py::dict &o) {
    const Scene &scene = *p.scene;
    const bool estimates = get<bool>(o, "patch_estimates");
    if (!scene.camera && !estimates)
        throw InputError(scene.source, "the scene has no camera (expected a \"camera\"; patch_estimates=True works without one)");
    if (!scene.has_emitter()) throw InputError(scene.source, "no surface emits light (expected a material with E > 0): the image would be black");
    const auto name = get<std::string>(o, "integrator");
    const auto integrator = pathtrace::parse_integrator(name);
    if (!integrator) throw InputError("integrator", "'" + name + "' is not one of path, path-mis, naive, bdpt");
    const Camera camera = scene.camera.value_or(Camera{});
    pathtrace::RenderOptions ro;
    ro.integrator.integrator = *integrator;
    ro.integrator.max_depth = get<int>(o, "max_depth");
    FilmOptions &film = ro.film;
    film.width = get<int>(o, "width") > 0 ? get<int>(o, "width") : camera.width;
    film.height = get<int>(o, "height") > 0 ? get<int>(o, "height") : camera.height;
    film.spp = get<int>(o, "spp");
    film.batches = std::min(get<int>(o, "batches"), film.spp);
    film.time_limit = get<double>(o, "time");
    film.stratified = !get<bool>(o, "independent");
    film.filter = filter_of(o);
    film.seed = get<std::uint64_t>(o, "seed");
    film.threads = get<int>(o, "threads");
    film.progress = get<bool>(o, "progress");
    film.label = "pathtrace " + name;
    film.max_memory = static_cast<std::size_t>(get<double>(o, "max_memory") * 1e9);
    pathtrace::PatchEstimateOptions po;
    po.integrator = ro.integrator;
    po.samples = get<int>(o, "patch_samples");
    po.shutter_open = camera.shutter_open;
    po.shutter_close = camera.shutter_close;
    po.seed = film.seed;
    po.threads = film.threads;
    po.progress = film.progress;
    struct Result {
        std::optional<pathtrace::RenderResult> render;
        std::vector<pathtrace::PatchEstimate> estimates;
    };
    const Result r = interruptible([&] {
        Result done;
        const pathtrace::TraceScene trace(*p.mesh, camera.shutter_open, camera.shutter_close);
        if (scene.camera) done.render = pathtrace::render(trace, camera, ro);
        if (estimates) done.estimates = pathtrace::patch_estimates(trace, po);
        return done;
    });
    py::dict out;
    out["warning"] = pathtrace::variance_warning(*integrator, *p.mesh);
    if (r.render) {
        const py::tuple images = image_arrays(r.render->film);
        out["image"] = images[0];
        out["variance"] = images[1];
        out["spp"] = r.render->film.spp;
        out["batches"] = r.render->film.batches;
        out["rays"] = r.render->rays;
        out["seconds"] = r.render->film.seconds;
    } else {
        out["image"] = py::none();
        out["variance"] = py::none();
    }
    if (estimates) {
        const auto n = static_cast<py::ssize_t>(r.estimates.size());
        out["patch_B"] = matrix(n, 3, [&](py::ssize_t i, py::ssize_t c) { return r.estimates[static_cast<std::size_t>(i)].B[static_cast<int>(c)]; });
        out["patch_stderr"] = matrix(n, 3, [&](py::ssize_t i, py::ssize_t c) { return r.estimates[static_cast<std::size_t>(i)].stderr_[static_cast<int>(c)]; });
    }
    return out;
}

/// The radiosity renderer (lambert radiosity's image.exr): B on the patches through the camera.
py::dict render(const PyPatches &p, const py::array_t<double, py::array::c_style | py::array::forcecast> &B, const py::dict &o) {
    if (!p.scene->camera) throw InputError(p.scene->source, "the scene has no camera (expected a \"camera\": set scene.camera)");
    if (B.ndim() != 2 || B.shape(0) != p.mesh->radiating_patches || B.shape(1) != 3)
        throw InputError("B", "expected an array of shape (" + std::to_string(p.mesh->radiating_patches) + ", 3): one row per radiating patch");
    radiosity::Radiosity b(B.shape(0), 3);
    const auto v = B.unchecked<2>();
    for (py::ssize_t i = 0; i < B.shape(0); ++i)
        for (int c = 0; c < 3; ++c) b(i, c) = v(i, c);
    radiosity::RenderOptions ro;
    ro.spp = get<int>(o, "spp");
    ro.batches = std::min(get<int>(o, "batches"), ro.spp);
    ro.width = get<int>(o, "width");
    ro.height = get<int>(o, "height");
    ro.filter = filter_of(o);
    ro.smooth = get<std::string>(o, "shading") == "smooth";
    ro.seed = get<std::uint64_t>(o, "seed");
    ro.threads = get<int>(o, "threads");
    ro.progress = get<bool>(o, "progress");
    ro.max_memory = static_cast<std::size_t>(get<double>(o, "max_memory") * 1e9);
    const Camera camera = *p.scene->camera;
    const FilmResult film = interruptible([&] { return radiosity::render_solution(*p.mesh, p.rays(), camera, b, ro); });
    const py::tuple images = image_arrays(film);
    return py::dict(py::arg("image") = images[0], py::arg("variance") = images[1]);
}

/// lambert compare: writes `outdir` and returns metrics.json's text.
std::string compare_run(const PyScene &s, const std::string &outdir, const py::dict &o) {
    const Scene &scene = *s.scene;
    compare::Options c;
    const double max_edge = get<double>(o, "max_edge");
    c.mesh.max_edge = max_edge;
    c.mesh.target_patches = get<int>(o, "patches");
    if (max_edge <= 0 && c.mesh.target_patches <= 0) c.mesh.max_edge = compare::default_max_edge(scene);
    c.levels = get<int>(o, "levels");
    c.ff = ff_options(o, scene.source, false);
    c.solver.solver = get<std::string>(o, "solver");
    c.solver.tol = get<double>(o, "tol");
    c.solver.max_iterations = get<int>(o, "max_iterations");
    c.hierarchical = hierarchical_options(o);
    c.stochastic = stochastic_options(o, c.solver.solver);
    c.smooth = get<std::string>(o, "shading") == "smooth";
    const auto name = get<std::string>(o, "integrator");
    const auto integrator = pathtrace::parse_integrator(name);
    if (!integrator) throw InputError("integrator", "'" + name + "' is not one of path, path-mis, naive, bdpt");
    c.integrator.integrator = *integrator;
    c.spp = get<int>(o, "spp");
    c.batches = std::min(get<int>(o, "batches"), c.spp);
    c.width = get<int>(o, "width");
    c.height = get<int>(o, "height");
    c.filter = filter_of(o);
    c.patch_samples = get<int>(o, "patch_samples");
    c.convergence_steps = get<int>(o, "steps");
    c.reference_spp = get<int>(o, "reference_spp");
    c.seed = get<std::uint64_t>(o, "seed");
    c.threads = get<int>(o, "threads");
    c.progress = get<bool>(o, "progress");
    c.report = get<bool>(o, "report");
    return interruptible([&] { return compare::run(scene, c, outdir, c.progress ? stderr : nullptr); });
}

}  // namespace

void bind_compute(py::module_ &m) {
    m.def("_form_factors", &form_factors);
    m.def("_radiosity", &solve_radiosity);
    m.def("_path_trace", &path_trace);
    m.def("_render", &render);
    m.def("_compare", &compare_run);
    m.def("solvers", [] {
        std::vector<std::string> names;
        for (const radiosity::SolverInfo &s : radiosity::solvers()) names.emplace_back(s.name);
        for (const char *s : {"hierarchical", "stochastic-jacobi", "random-walk", "auto"}) names.emplace_back(s);
        return names;
    }, "The radiosity solvers' names.");
    m.def("integrators", &pathtrace::integrator_names, "The path tracer's integrators.");
}

}  // namespace lambert::python
