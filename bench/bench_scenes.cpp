// The generated benchmark scenes (bench_scenes.h).
#include "bench/bench_scenes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace lambert::bench {

namespace {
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

}  // namespace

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

}  // namespace lambert::bench
