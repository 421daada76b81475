// Radiosity against the path tracer, on the same scene, camera, film and units.
//
// `run` solves the scene's radiosity at the mesh sizes h, h/2, … (form factors → a dense solve,
// or the hierarchical solver, which needs no matrix), renders the finest level's solution
// through the camera (for the hierarchy its leaf elements), and path-traces it with the same camera, filter, resolution and seed, then
// measures: image metrics with confidence intervals from the per-pixel variances; the
// per-patch comparison of B_i against the path tracer's per-patch estimates with their
// standard errors; a convergence study of the path tracer (spp doubling against a long
// reference, slope on log-log axes ≈ −½) and one of radiosity under mesh refinement (h, h/2,
// h/4 against the per-patch estimates, which separates discretisation error from noise).
// Everything goes to OUTDIR: both images (EXR with variance channels, PNG), the maps the report
// plots (NumPy .npy), patches.csv, metrics.json, and report.html, which compare/report.py makes
// with matplotlib from metrics.json.
#pragma once

#include "core/film.h"
#include "formfactor/formfactor.h"
#include "meshing/scene.h"
#include "pathtrace/integrator.h"
#include "radiosity/hierarchical.h"
#include "radiosity/stochastic.h"
#include "radiosity/radiosity.h"

#include <cstdio>
#include <filesystem>

namespace lambert::compare {

struct Options {
    MeshingOptions mesh;     // level 0; each refinement halves max_edge (or quadruples target_patches)
    int levels = 3;          // h, h/2, h/4
    formfactor::Options ff;
    radiosity::Options solver;  // solver.solver: a dense solver, "hierarchical", or "auto" (direct up to kAutoDenseLimit patches)
    radiosity::HierarchicalOptions hierarchical;
    radiosity::StochasticOptions stochastic;  // for solver.solver stochastic-jacobi or random-walk (its method is set from it)
    bool smooth = false;     // radiosity image shading
    pathtrace::IntegratorOptions integrator;  // path-mis
    int spp = 128, batches = 32;  // both images
    int width = 0, height = 0;   // 0: the camera's
    Filter filter;
    int patch_samples = 256;
    int convergence_steps = 6;   // path tracer at 1, 2, 4, … spp
    int reference_spp = 0;       // 0: 8 × the largest step
    std::uint64_t seed = 0;
    int threads = 0;
    bool progress = true;
    bool report = true;          // run compare/report.py for report.html
};

/// The default level-0 mesh size: 1/16 of the scene's bounding-box diagonal.
double default_max_edge(const Scene &scene);

/// Writes OUTDIR's files (see the header comment) and returns metrics.json's content as text.
/// `log` gets a short summary (nullptr: none).
std::string run(const Scene &scene, const Options &options, const std::filesystem::path &outdir, std::FILE *log);

/// Runs the report generator on OUTDIR (needs python3 with matplotlib and numpy). The script is
/// compiled into the executable; LAMBERT_PYTHON names the interpreter (default /usr/bin/python3).
void write_report(const std::filesystem::path &outdir);

/// A little-endian float32 NumPy array file of the given shape, written atomically.
void write_npy(const std::filesystem::path &path, const std::vector<float> &data, const std::vector<int> &shape);

}  // namespace lambert::compare
