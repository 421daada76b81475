#include "radiosity/render.h"

#include "core/frame.h"
#include "meshing/camera.h"

#include <algorithm>
#include <tuple>

namespace lambert::radiosity {

std::vector<std::array<Eigen::RowVector3d, 4>> corner_radiosity(const PatchMesh &mesh, const Radiosity &B) {
    // The corners of the patches, grouped by (surface, vertex) by one sort; each corner gets the
    // area average of B over the patches of its group that lie within kCrease of its own plane,
    // so a surface folded over an edge (a box's faces) keeps the edge sharp and a tessellated
    // curved one (a sphere, a scan) is shaded smooth.
    constexpr double kCrease = 0.866;  // cos 30°
    struct Corner {
        std::uint32_t surface, vertex, patch;
        int k;
    };
    const auto n = static_cast<std::uint32_t>(B.rows());
    std::vector<Corner> corners;
    corners.reserve(std::size_t(n) * 4);
    for (std::uint32_t i = 0; i < n; ++i) {
        const Patch &p = mesh.patches[i];
        for (int k = 0; k < p.vertex_count(); ++k) corners.push_back({p.surface, p.v[k], i, k});
    }
    std::sort(corners.begin(), corners.end(), [](const Corner &a, const Corner &b) {
        return std::tie(a.surface, a.vertex, a.patch, a.k) < std::tie(b.surface, b.vertex, b.patch, b.k);
    });
    std::vector<std::array<Eigen::RowVector3d, 4>> out(n);
    for (std::size_t lo = 0; lo < corners.size();) {
        std::size_t hi = lo + 1;
        while (hi < corners.size() && corners[hi].surface == corners[lo].surface && corners[hi].vertex == corners[lo].vertex) ++hi;
        for (std::size_t a = lo; a < hi; ++a) {
            const Patch &P = mesh.patches[corners[a].patch];
            Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
            double weight = 0;
            for (std::size_t b = lo; b < hi; ++b) {
                const Patch &Q = mesh.patches[corners[b].patch];
                if (glm::dot(P.normal, Q.normal) < kCrease) continue;
                sum += Q.area * B.row(corners[b].patch);
                weight += Q.area;
            }
            out[corners[a].patch][corners[a].k] = sum / weight;  // weight ≥ P's own area > 0
        }
        lo = hi;
    }
    for (std::uint32_t i = 0; i < n; ++i)
        for (int k = mesh.patches[i].vertex_count(); k < 4; ++k) out[i][k] = out[i][k - 1];
    return out;
}

Eigen::RowVector3d interpolate(const PatchMesh &mesh, std::uint32_t patch, const Point3 &p,
                               const std::array<Eigen::RowVector3d, 4> &c) {
    const Patch &P = mesh.patches[patch];
    const Frame frame = Frame::from_normal(P.normal);
    auto local = [&](const Point3 &q) {
        const Vector3 l = frame.to_local(q - mesh.vertices[P.v[0]]);
        return Point2(l.x, l.y);
    };
    const Point2 a = local(mesh.vertices[P.v[0]]), b = local(mesh.vertices[P.v[1]]), d2 = local(mesh.vertices[P.v[2]]), x = local(p);
    if (P.is_triangle()) {
        const double det = (b.x - a.x) * (d2.y - a.y) - (d2.x - a.x) * (b.y - a.y);
        const double l1 = ((x.x - a.x) * (d2.y - a.y) - (d2.x - a.x) * (x.y - a.y)) / det;
        const double l2 = ((b.x - a.x) * (x.y - a.y) - (x.x - a.x) * (b.y - a.y)) / det;
        return (1 - l1 - l2) * c[0] + l1 * c[1] + l2 * c[2];
    }
    // Invert the bilinear map q(u, v) = (1−u)(1−v) q₀ + u(1−v) q₁ + uv q₂ + (1−u)v q₃ by Newton.
    const Point2 q0 = a, q1 = b, q2 = d2, q3 = local(mesh.vertices[P.v[3]]);
    double u = 0.5, v = 0.5;
    for (int it = 0; it < 20; ++it) {
        const Point2 q = (1 - u) * (1 - v) * q0 + u * (1 - v) * q1 + u * v * q2 + (1 - u) * v * q3;
        const Point2 du = (1 - v) * (q1 - q0) + v * (q2 - q3), dv = (1 - u) * (q3 - q0) + u * (q2 - q1);
        const Point2 r = q - x;
        const double det = du.x * dv.y - du.y * dv.x;
        if (det == 0) break;
        const double su = (r.x * dv.y - r.y * dv.x) / det, sv = (du.x * r.y - du.y * r.x) / det;
        u = std::clamp(u - su, 0.0, 1.0);
        v = std::clamp(v - sv, 0.0, 1.0);
        if (std::abs(su) + std::abs(sv) < 1e-12) break;
    }
    return (1 - u) * (1 - v) * c[0] + u * (1 - v) * c[1] + u * v * c[2] + (1 - u) * v * c[3];
}

FilmResult render_solution(const PatchMesh &mesh, const RayScene &scene, const Camera &cam, const Radiosity &B,
                           const RenderOptions &o) {
    Camera camera = cam;
    if (o.width > 0) camera.width = o.width;
    if (o.height > 0) camera.height = o.height;
    const CameraModel model(camera);
    const std::vector<std::array<Eigen::RowVector3d, 4>> corners = o.smooth ? corner_radiosity(mesh, B) : decltype(corners){};
    const auto radiating = static_cast<std::uint32_t>(B.rows());
    const SampleFn radiance = [&](const FilmSample &s, Rng &rng) -> RGB {
        const CameraRay ray = model.generate(s.film, {rng.uniform(), rng.uniform()}, rng.uniform());
        const auto hit = scene.intersect(ray.origin, ray.direction);
        if (!hit || hit->patch >= radiating || glm::dot(ray.direction, mesh.patches[hit->patch].normal) >= 0) return RGB(0.0);
        const Eigen::RowVector3d b = o.smooth ? interpolate(mesh, hit->patch, hit->p, corners[hit->patch]) : Eigen::RowVector3d(B.row(hit->patch));
        return RGB(b(0), b(1), b(2)) * kInvPi;
    };
    FilmOptions film;
    film.width = camera.width, film.height = camera.height;
    film.spp = o.spp, film.batches = o.batches;
    film.filter = o.filter, film.seed = o.seed, film.threads = o.threads, film.progress = o.progress;
    film.label = "rendering the radiosity solution";
    film.max_memory = o.max_memory;
    return render_film(film, radiance);
}

}  // namespace lambert::radiosity
