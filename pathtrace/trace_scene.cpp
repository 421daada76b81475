#include "pathtrace/trace_scene.h"

#include "core/sampling.h"

#include <algorithm>

namespace lambert::pathtrace {

std::unique_ptr<RayScene> TraceScene::build(const PatchMesh &mesh, double open, double close, std::vector<Point3> &vertices,
                                            std::vector<Vector3> &velocities) {
    const bool moving = close > open && std::any_of(mesh.surfaces.begin(), mesh.surfaces.end(),
                                                    [](const PatchSurface &s) { return s.velocity != Vector3(0.0); });
    if (!moving) {
        const auto quads = mesh.index_quads();
        return std::make_unique<RayScene>(mesh.vertices, quads);
    }
    // Vertices are shared across surfaces, which may move differently: one vertex per corner.
    std::vector<std::array<std::uint32_t, 4>> quads(mesh.patches.size());
    for (std::size_t i = 0; i < mesh.patches.size(); ++i) {
        const Patch &p = mesh.patches[i];
        for (int k = 0; k < 4; ++k) {
            quads[i][k] = static_cast<std::uint32_t>(vertices.size());
            vertices.push_back(mesh.vertices[p.v[k]]);
            velocities.push_back(mesh.surfaces[p.surface].velocity);
        }
    }
    return std::make_unique<RayScene>(vertices, quads, Motion{velocities, open, close});
}

TraceScene::TraceScene(const PatchMesh &mesh, double open, double close)
    : mesh_(mesh), rays_ptr_(build(mesh, open, close, vertices_, velocities_)), rays_(*rays_ptr_) {
    moving_ = !velocities_.empty();
    for (const PatchSurface &s : mesh.surfaces) {
        Material m = s.material;
        if (s.obstruction_only) m = Material{};
        brdf_.emplace_back(m);
        Le_.push_back(m.E * kInvPi);
    }
    light_pdf_.assign(mesh.patches.size(), 0.0);
    std::vector<double> power;
    for (std::uint32_t i = 0; i < mesh.radiating_patches; ++i) {
        const double p = (Le_[mesh.patches[i].surface].x + Le_[mesh.patches[i].surface].y + Le_[mesh.patches[i].surface].z) / 3 *
                         kPi * mesh.patches[i].area;
        if (p <= 0) continue;
        light_patch_.push_back(i);
        power.push_back(p);
        power_ += p;
    }
    double sum = 0;
    for (std::size_t k = 0; k < light_patch_.size(); ++k) {
        sum += power[k];
        light_cdf_.push_back(sum / power_);
        light_pdf_[light_patch_[k]] = power[k] / power_ / mesh.patches[light_patch_[k]].area;
    }
    if (!light_cdf_.empty()) light_cdf_.back() = 1.0;
}

bool TraceScene::intersect(const Point3 &origin, const Vector3 &direction, std::uint32_t from_patch, double time, SurfacePoint &hit) const {
    count_rays(1);
    const auto h = rays_.intersect(origin, direction, std::numeric_limits<double>::infinity(), from_patch, time);
    if (!h) return false;
    hit.p = h->p;
    hit.patch = h->patch;
    hit.n = mesh_.patches[h->patch].normal;
    return true;
}

bool TraceScene::visible(const SurfacePoint &a, const SurfacePoint &b, double time) const {
    count_rays(1);
    // Lift both ends off their patches by ε along the normals toward each other (see ray_scene.h).
    const double eps = rays_.epsilon();
    const Vector3 d = b.p - a.p;
    const Point3 from = a.p + (glm::dot(a.n, d) >= 0 ? eps : -eps) * a.n;
    const Point3 to = b.p + (glm::dot(b.n, d) <= 0 ? eps : -eps) * b.n;
    return !rays_.occluded(from, to, a.patch, b.patch, time);
}

LightSample TraceScene::sample_light(double u_select, Point2 u, double time) const {
    LightSample s;
    if (light_patch_.empty()) return s;
    const auto k = static_cast<std::size_t>(std::upper_bound(light_cdf_.begin(), light_cdf_.end(), u_select) - light_cdf_.begin());
    const std::uint32_t patch = light_patch_[std::min(k, light_patch_.size() - 1)];
    s.point.patch = patch;
    s.point.p = sample_patch(patch, u, time);
    s.point.n = mesh_.patches[patch].normal;
    s.pdf_area = light_pdf_[patch];
    s.Le = Le(patch);
    return s;
}

double TraceScene::light_pdf(std::uint32_t patch) const { return light_pdf_[patch]; }

Point3 TraceScene::moved(std::uint32_t patch, const Point3 &p, double time) const {
    if (!moving_) return p;
    return p + time * mesh_.surfaces[mesh_.patches[patch].surface].velocity;
}

Point3 TraceScene::sample_patch(std::uint32_t patch, Point2 u, double time) const {
    std::array<Point3, 4> storage;
    return moved(patch, warp::square_to_uniform_polygon(mesh_.corners(patch, storage), u), time);
}

std::uint64_t TraceScene::rays_traced() const {
    std::uint64_t n = 0;
    for (const std::uint64_t c : counters_) n += c;
    return n;
}

}  // namespace lambert::pathtrace
