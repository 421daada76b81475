// Hierarchical radiosity at scale: time, peak memory, links and nodes against the number of
// input triangles, on scenes the benchmark generates (deterministic, no files):
//  1. "room": a room 8 × 6 × 3 m lit by two ceiling panels, with K ≈ √N / 4 objects on a grid
//     over its floor (spheres, tables on four legs, cabinets, columns), every surface
//     tessellated into triangles, a quarter of them the room's shell: N = 10³ … 10⁶.
//  2. "bunny" (with --bunny FILE, the Stanford bunny as bench/fetch_bunny.sh writes it): the
//     scan 1.2 m tall in the same room, each triangle split 1 → 4 at its edges' midpoints
//     0 … 4 times (3,674 … 940,544 triangles), the shell a third as many.
// Each case is solved with `lambert radiosity`'s defaults for --solver hierarchical (ε = 1e-2,
// min area 1e-4 of the radiating area, the faces as input patches) on all cores; the time
// counts meshing, the ray scene and the solve. Up to --dense-max patches (default 16,000) the
// dense path (`hybrid` form factors, `direct` LU) runs on the same mesh in the same run, for
// its time and memory and the hierarchy's difference from it (relative RMS over the patches,
// area-weighted), as solved and with its elements held to the input patches ("unsplit": the
// links' error alone, where the first also holds the dense solve's coarser discretisation). Peak memory is the process's resident peak, reset before each case.
// Prints the tables and the fitted slope of log time against log N, and writes JSON.
// Usage: bench_hierarchical [--quick] [--min N] [--max N] [--dense-max N] [--bunny FILE] [--epsilon E] [--dense-samples N]
//                           [--json FILE]
#include "core/memory.h"
#include "core/ray_scene.h"
#include "formfactor/formfactor.h"
#include "meshing/patch_mesh.h"
#include "meshing/scene.h"
#include "radiosity/hierarchical.h"
#include "radiosity/radiosity.h"

#include <malloc.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

using namespace lambert;

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr double kW = 8, kD = 6, kH = 3;  // the room, metres: x, z, y up

/// Surfaces of triangles; every shape's front (right-hand rule) faces out of it.
class SceneBuilder {
  public:
    explicit SceneBuilder(std::string name) {
        scene_.name = name;
        scene_.source = "bench:" + name;
    }
    Surface &surface(const std::string &name, RGB rho, RGB E = RGB(0.0)) {
        Surface &s = scene_.surfaces.emplace_back();
        s.name = name;
        s.material.rho = rho;
        s.material.E = E;
        s.where = scene_.source + ": " + name;
        return s;
    }
    /// o + s u + t v, s, t ∈ [0, 1], as nu × nv cells of two triangles; front u × v.
    static void grid(Surface &s, const Point3 &o, const Vector3 &u, const Vector3 &v, int nu, int nv) {
        auto at = [&](int i, int j) { return o + (double(i) / nu) * u + (double(j) / nv) * v; };
        for (int j = 0; j < nv; ++j)
            for (int i = 0; i < nu; ++i) {
                s.faces.push_back({{at(i, j), at(i + 1, j), at(i + 1, j + 1)}, {}});
                s.faces.push_back({{at(i, j), at(i + 1, j + 1), at(i, j + 1)}, {}});
            }
    }
    /// An axis-aligned box [lo, hi], m × m cells a face; without its bottom (it stands on something).
    static void box(Surface &s, const Point3 &lo, const Point3 &hi, int m) {
        const Vector3 x(hi.x - lo.x, 0, 0), y(0, hi.y - lo.y, 0), z(0, 0, hi.z - lo.z);
        grid(s, lo + y, z, x, m, m);      // top, +y
        grid(s, lo, z, y, m, m);          // −x
        grid(s, lo + x, y, z, m, m);      // +x
        grid(s, lo, y, x, m, m);          // −z
        grid(s, lo + z, x, y, m, m);      // +z
    }
    /// A UV sphere of 2 · rings facets around and `rings` rings, as triangles.
    static void sphere(Surface &s, const Point3 &c, double r, int rings) {
        const int around = 2 * rings;
        auto at = [&](int ring, int k) {
            const double theta = kPi * ring / rings, phi = 2 * kPi * k / around;
            return c + r * Vector3(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
        };
        for (int ring = 0; ring < rings; ++ring)
            for (int k = 0; k < around; ++k) {
                const Point3 a = at(ring, k), b = at(ring, k + 1), d = at(ring + 1, k), e = at(ring + 1, k + 1);
                if (ring > 0) s.faces.push_back({{a, b, d}, {}});
                if (ring + 1 < rings) s.faces.push_back({{b, e, d}, {}});
            }
    }
    /// The room's six walls facing in, about `triangles` triangles, and two ceiling panels.
    void room(std::size_t triangles) {
        const double cell = std::sqrt(2 * 2 * (kW * kD + kW * kH + kD * kH) / double(std::max<std::size_t>(triangles, 12)));
        auto cells = [&](double length) { return std::max(1, static_cast<int>(std::lround(length / cell))); };
        const Vector3 X(kW, 0, 0), Y(0, kH, 0), Z(0, 0, kD);
        grid(surface("floor", RGB(0.55, 0.45, 0.35)), Point3(0, 0, 0), Z, X, cells(kD), cells(kW));
        grid(surface("ceiling", RGB(0.75)), Point3(0, kH, 0), X, Z, cells(kW), cells(kD));
        grid(surface("wall_west", RGB(0.7, 0.3, 0.25)), Point3(0, 0, 0), Y, Z, cells(kH), cells(kD));
        grid(surface("wall_east", RGB(0.25, 0.35, 0.7)), Point3(kW, 0, 0), Z, Y, cells(kD), cells(kH));
        grid(surface("wall_north", RGB(0.7)), Point3(0, 0, 0), X, Y, cells(kW), cells(kH));
        grid(surface("wall_south", RGB(0.7)), Point3(0, 0, kD), Y, X, cells(kH), cells(kW));
        for (int k = 0; k < 2; ++k) {  // 1.5 × 1 m panels 1 cm under the ceiling, facing down
            const Point3 o(kW * (k + 1) / 3 - 0.75, kH - 0.01, kD / 2 - 0.5);
            grid(surface("light_" + std::to_string(k), RGB(0.0), RGB(40, 36, 30)), o, Vector3(1.5, 0, 0), Vector3(0, 0, 1), 3, 2);
        }
    }
    std::size_t triangles() const {
        std::size_t n = 0;
        for (const Surface &s : scene_.surfaces) n += s.faces.size();
        return n;
    }
    Scene take() { return std::move(scene_); }

  private:
    Scene scene_;
};

/// The furnished room of about `n` triangles.
Scene room_scene(std::size_t n) {
    SceneBuilder b("room_" + std::to_string(n));
    b.room(n / 4);
    const int K = std::clamp(static_cast<int>(std::lround(std::sqrt(double(n)) / 4)), 4, 400);
    const int gx = std::max(2, static_cast<int>(std::lround(std::sqrt(K * kW / kD)))), gz = (K + gx - 1) / gx;
    const double per_object = 0.75 * double(n) / (gx * gz);
    const double cx = (kW - 1) / gx, cz = (kD - 1) / gz, size = 0.7 * std::min(cx, cz);
    for (int k = 0; k < gx * gz; ++k) {
        const int i = k % gx, j = k / gx;
        const Point3 c(0.5 + (i + 0.5) * cx, 0, 0.5 + (j + 0.5) * cz);
        const double s = size * (0.8 + 0.2 * ((k * 7) % 5) / 4.0);  // sizes vary, deterministically
        const std::string id = std::to_string(k);
        switch (k % 4) {
        case 0: {
            SceneBuilder::sphere(b.surface("sphere_" + id, RGB(0.8, 0.75, 0.3)), c + Vector3(0, s / 2, 0), s / 2,
                                 std::max(3, static_cast<int>(std::lround(std::sqrt(per_object / 4)))));
            break;
        }
        case 1: {  // a table: a top 5 cm thick at 0.7 s, four legs
            Surface &t = b.surface("table_" + id, RGB(0.5, 0.35, 0.2));
            const double h = 0.7 * s, leg = 0.06 * s;
            SceneBuilder::box(t, c + Vector3(-s / 2, h, -s / 2), c + Vector3(s / 2, h + 0.05 * s, s / 2),
                              std::max(1, static_cast<int>(std::lround(std::sqrt(per_object / 20)))));
            for (int l = 0; l < 4; ++l) {
                const Point3 corner = c + Vector3((l & 1 ? 1 : -1) * (s / 2 - leg), 0, (l & 2 ? 1 : -1) * (s / 2 - leg));
                SceneBuilder::box(t, corner - Vector3(leg / 2, 0, leg / 2), corner + Vector3(leg / 2, h, leg / 2),
                                  std::max(1, static_cast<int>(std::lround(std::sqrt(per_object / 80)))));
            }
            break;
        }
        case 2: {
            SceneBuilder::box(b.surface("cabinet_" + id, RGB(0.3, 0.55, 0.35)), c - Vector3(s / 2, 0, s / 3),
                              c + Vector3(s / 2, 1.5 * s, s / 3), std::max(1, static_cast<int>(std::lround(std::sqrt(per_object / 10)))));
            break;
        }
        default: {  // a column to the ceiling
            SceneBuilder::box(b.surface("column_" + id, RGB(0.65)), c - Vector3(s / 6, 0, s / 6), c + Vector3(s / 6, kH, s / 6),
                              std::max(1, static_cast<int>(std::lround(std::sqrt(per_object / 10)))));
            break;
        }
        }
    }
    return b.take();
}

/// The bunny (triangles as read), 1.2 m tall on the floor at the room's centre, each triangle
/// split into four `splits` times.
Scene bunny_scene(const std::vector<Polygon> &bunny, int splits) {
    std::vector<Polygon> faces = bunny;
    for (int k = 0; k < splits; ++k) {
        std::vector<Polygon> finer;
        finer.reserve(faces.size() * 4);
        for (const Polygon &f : faces) {
            const Point3 &a = f.outer[0], &b = f.outer[1], &c = f.outer[2];
            const Point3 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
            finer.push_back({{a, ab, ca}, {}});
            finer.push_back({{ab, b, bc}, {}});
            finer.push_back({{ca, bc, c}, {}});
            finer.push_back({{ab, bc, ca}, {}});
        }
        faces = std::move(finer);
    }
    Point3 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (const Polygon &f : faces)
        for (const Point3 &p : f.outer) lo = glm::min(lo, p), hi = glm::max(hi, p);
    const double scale = 1.2 / (hi.y - lo.y);
    const Point3 base(0.5 * (lo.x + hi.x), lo.y, 0.5 * (lo.z + hi.z)), at(kW / 2, 0.001, kD / 2);
    SceneBuilder b("bunny_" + std::to_string(faces.size()));
    b.room(std::max<std::size_t>(2000, faces.size() / 3));
    Surface &s = b.surface("bunny", RGB(0.75, 0.72, 0.68));
    for (Polygon &f : faces) {
        for (Point3 &p : f.outer) p = at + scale * (p - base);
        s.faces.push_back(std::move(f));
    }
    return b.take();
}

/// The bunny's triangles from an OBJ (v and f lines, as fetch_bunny.sh writes it); degenerate
/// triangles of the scan (zero area) are left out.
std::vector<Polygon> read_bunny(const std::string &path) {
    std::ifstream in(path);
    if (!in) {
        std::fprintf(stderr, "%s: error: cannot read (make it with bench/fetch_bunny.sh)\n", path.c_str());
        std::exit(1);
    }
    std::vector<Point3> v;
    std::vector<Polygon> faces;
    std::string tag;
    while (in >> tag) {
        if (tag == "v") {
            double x, y, z;
            in >> x >> y >> z;
            v.emplace_back(x, y, z);
        } else if (tag == "f") {
            std::size_t a, b, c;
            in >> a >> b >> c;
            const Polygon f{{v.at(a - 1), v.at(b - 1), v.at(c - 1)}, {}};
            if (glm::length(glm::cross(f.outer[1] - f.outer[0], f.outer[2] - f.outer[0])) > 1e-12) faces.push_back(f);
        } else {
            std::getline(in, tag);
        }
    }
    return faces;
}

struct Case {
    std::string family;
    std::size_t triangles = 0, patches = 0, leaves = 0, links = 0, nodes = 0;
    std::size_t element_links = 0, partial = 0, sweeps = 0;
    int passes = 0;
    double seconds = 0, mesh_seconds = 0, solve_seconds = 0, error_estimate = 0;
    std::size_t peak_bytes = 0;
    // The dense path on the same mesh, where run.
    bool dense = false;
    double dense_seconds = 0, dense_ff_seconds = 0, dense_difference = 0, dense_difference_unsplit = 0;
    std::size_t dense_peak_bytes = 0;
};

/// Relative RMS of a − b over patches and channels, area-weighted.
double relative_rms(const PatchMesh &mesh, const radiosity::Radiosity &a, const radiosity::Radiosity &b) {
    double num = 0, den = 0;
    for (Eigen::Index i = 0; i < a.rows(); ++i)
        for (int c = 0; c < 3; ++c) {
            const double A = mesh.patches[static_cast<std::size_t>(i)].area;
            num += A * (a(i, c) - b(i, c)) * (a(i, c) - b(i, c));
            den += A * b(i, c) * b(i, c);
        }
    return std::sqrt(num / den);
}

double g_epsilon = radiosity::HierarchicalOptions{}.epsilon;
int g_dense_samples = 0;  // hybrid's shadow rays per Gauss point; 0: its default

/// Hands the heap that earlier cases freed back to the system, then starts the resident peak
/// over: without the first, a small case after a large one reads the large one's heap.
void reset_peak() {
    malloc_trim(0);
    reset_peak_resident();
}

Case run_case(const std::string &family, const Scene &scene, std::size_t dense_max) {
    Case c;
    c.family = family;
    for (const Surface &s : scene.surfaces) c.triangles += s.faces.size();
    reset_peak();
    const auto start = Clock::now();
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = HUGE_VAL});
    c.mesh_seconds = seconds_since(start);
    const auto quads = mesh.index_quads();
    const RayScene rays(mesh.vertices, quads);
    radiosity::HierarchicalOptions o;
    o.progress = false;
    o.epsilon = g_epsilon;
    const radiosity::HierarchicalSolution s = radiosity::solve_hierarchical(mesh, rays, o);
    c.seconds = seconds_since(start);
    c.solve_seconds = s.record.seconds;
    c.peak_bytes = peak_resident_bytes();
    c.patches = mesh.radiating_patches;
    c.leaves = s.stats.leaves;
    c.links = s.stats.links;
    c.nodes = s.stats.nodes;
    c.element_links = s.stats.element_links;
    c.partial = s.stats.partial;
    c.sweeps = static_cast<std::size_t>(s.record.iterations);
    c.passes = s.stats.passes;
    c.error_estimate = s.stats.error_estimate;
    if (c.patches <= dense_max) {
        reset_peak();
        const auto t = Clock::now();
        formfactor::Options fo;
        fo.progress = false;
        fo.samples = g_dense_samples;
        const formfactor::FormFactors F = formfactor::compute(mesh, rays, fo);
        c.dense_ff_seconds = seconds_since(t);
        radiosity::Options so;
        so.solver = "direct";
        const radiosity::Solution dense = radiosity::solve(radiosity::make_system(mesh, F), so);
        c.dense_seconds = seconds_since(t) + c.mesh_seconds;
        c.dense_peak_bytes = peak_resident_bytes();
        c.dense_difference = relative_rms(mesh, s.patch_B, dense.B);
        c.dense = true;
        // The same comparison with the hierarchy's elements held to the input patches (no split
        // below them): the links' error alone, without the dense solve's coarser discretisation.
        radiosity::HierarchicalOptions same = o;
        same.min_area = HUGE_VAL;
        c.dense_difference_unsplit = relative_rms(mesh, radiosity::solve_hierarchical(mesh, rays, same).patch_B, dense.B);
    }
    return c;
}

void print_header() {
    std::printf("%-6s %9s %9s %9s %10s %6s %7s %10s %6s %6s %9s %10s %9s | %9s %10s %9s %9s\n", "scene", "triangles", "leaves", "links",
                "links/leaf", "EE %", "part. %", "nodes", "passes", "sweeps", "seconds", "peak", "estimate", "dense s", "dense peak", "rel RMS",
                "unsplit");
}

void print_case(const Case &c) {
    std::printf("%-6s %9zu %9zu %9zu %10.1f %6.1f %7.1f %10zu %6d %6zu %9.2f %10s %9.3g", c.family.c_str(), c.triangles, c.leaves, c.links,
                double(c.links) / double(c.leaves), 100.0 * double(c.element_links) / double(c.links), 100.0 * double(c.partial) / double(c.links),
                c.nodes, c.passes, c.sweeps, c.seconds, format_bytes(double(c.peak_bytes)).c_str(), c.error_estimate);
    if (c.dense)
        std::printf(" | %9.1f %10s %9.2e %9.2e\n", c.dense_seconds, format_bytes(double(c.dense_peak_bytes)).c_str(), c.dense_difference,
                    c.dense_difference_unsplit);
    else std::printf(" |\n");
    std::fflush(stdout);
}

/// Least-squares slope of log seconds against log triangles over the cases with at least `from` triangles.
double slope(const std::vector<Case> &cases, std::size_t from) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (const Case &c : cases) {
        if (c.triangles < from) continue;
        const double x = std::log(double(c.triangles)), y = std::log(c.seconds);
        sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
    }
    return n < 2 ? std::nan("") : (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

nlohmann::json to_json(const Case &c) {
    nlohmann::json j = {{"triangles", c.triangles}, {"patches", c.patches},        {"leaves", c.leaves},
                        {"links", c.links},         {"element_links", c.element_links}, {"partly_visible_links", c.partial},
                        {"nodes", c.nodes},         {"passes", c.passes},          {"sweeps", c.sweeps},
                        {"seconds", c.seconds},     {"mesh_seconds", c.mesh_seconds}, {"solve_seconds", c.solve_seconds},
                        {"peak_bytes", c.peak_bytes}, {"error_estimate", c.error_estimate}};
    if (c.dense)
        j["dense"] = {{"seconds", c.dense_seconds}, {"form_factor_seconds", c.dense_ff_seconds}, {"peak_bytes", c.dense_peak_bytes},
                      {"relative_rms_difference", c.dense_difference}, {"relative_rms_difference_unsplit", c.dense_difference_unsplit}};
    return j;
}

/// The family's figures: the cases, the slopes, the targets of 10⁵ and 10⁶ triangles.
nlohmann::json summarise(const std::string &family, const std::vector<Case> &cases) {
    const double all = slope(cases, 0), large = slope(cases, 10'000);
    std::printf("%s: slope of log time against log triangles %.3f (all sizes), %.3f (10^4 triangles and more); target <= 1.2\n",
                family.c_str(), all, large);
    nlohmann::json j;
    for (const Case &c : cases) j["cases"].push_back(to_json(c));
    j["slope"] = all;
    j["slope_from_1e4"] = large;
    for (const Case &c : cases) {
        const bool e5 = c.triangles >= 90'000 && c.triangles <= 110'000, e6 = c.triangles >= 900'000 && c.triangles <= 1'100'000;
        if (!e5 && !e6) continue;
        const double limit_s = e5 ? 60 : 600, limit_bytes = e5 ? 2e9 : 8e9;
        const bool met = c.seconds < limit_s && double(c.peak_bytes) < limit_bytes;
        std::printf("%s: %zu triangles in %.1f s and %s (target: under %.0f s and %.0f GB): %s\n", family.c_str(), c.triangles, c.seconds,
                    format_bytes(double(c.peak_bytes)).c_str(), limit_s, limit_bytes * 1e-9, met ? "met" : "NOT met");
        j[e5 ? "target_1e5" : "target_1e6"] = {{"triangles", c.triangles}, {"seconds", c.seconds}, {"peak_bytes", c.peak_bytes}, {"met", met}};
    }
    return j;
}
}  // namespace

int main(int argc, char **argv) {
    bool quick = false;
    std::size_t min_triangles = 0, max_triangles = 1'000'000, dense_max = 16'000;
    std::string json_path = "bench_hierarchical.json", bunny_path;
    for (int k = 1; k < argc; ++k) {
        if (!std::strcmp(argv[k], "--quick")) quick = true;
        else if (!std::strcmp(argv[k], "--max") && k + 1 < argc) max_triangles = std::strtoull(argv[++k], nullptr, 10);
        else if (!std::strcmp(argv[k], "--min") && k + 1 < argc) min_triangles = std::strtoull(argv[++k], nullptr, 10);
        else if (!std::strcmp(argv[k], "--dense-max") && k + 1 < argc) dense_max = std::strtoull(argv[++k], nullptr, 10);
        else if (!std::strcmp(argv[k], "--bunny") && k + 1 < argc) bunny_path = argv[++k];
        else if (!std::strcmp(argv[k], "--json") && k + 1 < argc) json_path = argv[++k];
        else if (!std::strcmp(argv[k], "--epsilon") && k + 1 < argc) g_epsilon = std::atof(argv[++k]);
        else if (!std::strcmp(argv[k], "--dense-samples") && k + 1 < argc) g_dense_samples = std::atoi(argv[++k]);
        else {
            std::fprintf(stderr, "usage: bench_hierarchical [--quick] [--min TRIANGLES] [--max TRIANGLES] [--dense-max PATCHES] [--bunny FILE] [--epsilon E] [--dense-samples N] [--json FILE]\n");
            return 2;
        }
    }
    if (quick) max_triangles = std::min<std::size_t>(max_triangles, 30'000), dense_max = std::min<std::size_t>(dense_max, 4000);
    nlohmann::json out;
    out["epsilon"] = g_epsilon;
    out["note"] = "hierarchical radiosity with the CLI's defaults (epsilon 1e-2 unless --epsilon, min area 1e-4 of the radiating area), the faces as "
                  "input patches, all cores; seconds = meshing + ray scene + solve; peak = resident peak, reset before each case; "
                  "dense = hybrid form factors + direct LU on the same mesh, rel RMS = the hierarchy's per-patch B against it (unsplit: its "
                  "elements held to the input patches)";

    std::printf("1. Furnished room: objects on a grid, every surface triangles\n");
    print_header();
    std::vector<Case> room;
    // A case that outgrows the memory budget (the solver stops with a message) ends its family.
    auto attempt = [&](const std::string &family, const Scene &scene, std::vector<Case> &cases, nlohmann::json &failed) {
        try {
            cases.push_back(run_case(family, scene, dense_max));
            print_case(cases.back());
            return true;
        } catch (const std::exception &e) {
            std::printf("%-6s %s: %s\n", family.c_str(), scene.name.c_str(), e.what());
            failed = {{"scene", scene.name}, {"error", e.what()}};
            return false;
        }
    };
    nlohmann::json failed;
    for (const std::size_t n : {1'000, 3'000, 10'000, 16'000, 30'000, 100'000, 300'000, 1'000'000}) {
        if (n < min_triangles) continue;
        if (n > max_triangles || !attempt("room", room_scene(n), room, failed)) break;
    }
    out["room"] = summarise("room", room);
    if (!failed.is_null()) out["room"]["failed"] = failed;

    if (!bunny_path.empty()) {
        const std::vector<Polygon> bunny = read_bunny(bunny_path);
        std::printf("\n2. Stanford bunny (%zu triangles of the scan) in the room, split 1 -> 4 per level\n", bunny.size());
        print_header();
        std::vector<Case> cases;
        failed = nullptr;
        for (int splits = 0; splits <= 4; ++splits) {
            const Scene scene = bunny_scene(bunny, splits);
            std::size_t n = 0;
            for (const Surface &s : scene.surfaces) n += s.faces.size();
            if (n < min_triangles) continue;
            if (n > max_triangles + max_triangles / 3 || !attempt("bunny", scene, cases, failed)) break;
        }
        out["bunny"] = summarise("bunny", cases);
        if (!failed.is_null()) out["bunny"]["failed"] = failed;
    }
    std::ofstream(json_path) << out.dump(2) << "\n";
    std::printf("wrote %s\n", json_path.c_str());
    return 0;
}
