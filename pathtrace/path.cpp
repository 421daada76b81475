// The unidirectional integrators: path (the lecture's), path-mis and naive.
#include "core/frame.h"
#include "core/sampling.h"
#include "pathtrace/integrator.h"

namespace lambert::pathtrace {

std::optional<Integrator> parse_integrator(const std::string &name) {
    if (name == "path") return Integrator::path;
    if (name == "path-mis") return Integrator::path_mis;
    if (name == "naive") return Integrator::naive;
    if (name == "bdpt") return Integrator::bdpt;
    return std::nullopt;
}

std::string integrator_name(Integrator i) {
    switch (i) {
        case Integrator::path: return "path";
        case Integrator::path_mis: return "path-mis";
        case Integrator::naive: return "naive";
        case Integrator::bdpt: return "bdpt";
    }
    return "?";
}

std::vector<std::string> integrator_names() { return {"path", "path-mis", "naive", "bdpt"}; }

RGB incident_radiance(const TraceScene &scene, const IntegratorOptions &o, const PathStart &start, Rng &rng) {
    switch (o.integrator) {
        case Integrator::path: return radiance_path(scene, o, start, rng);
        case Integrator::path_mis: return radiance_path_mis(scene, o, start, rng);
        case Integrator::naive: return radiance_naive(scene, o, start, rng);
        case Integrator::bdpt: return radiance_bdpt(scene, o, start, rng);
    }
    return RGB(0.0);
}

bool sample_direct(const TraceScene &scene, const SurfacePoint &x, double time, Point2 u, double u_select, DirectSample &out) {
    if (!scene.has_lights()) return false;
    const LightSample ls = scene.sample_light(u_select, u, time);
    if (ls.point.patch == x.patch) return false;  // a planar patch does not light itself
    Vector3 d = ls.point.p - x.p;
    const double r2 = glm::dot(d, d);
    if (!(r2 > 0)) return false;
    d /= std::sqrt(r2);
    const double cos_x = glm::dot(x.n, d), cos_l = -glm::dot(ls.point.n, d);
    if (cos_x <= 0 || cos_l <= 0) return false;
    if (!scene.visible(x, ls.point, time)) return false;
    out.wi = d;
    out.Le_G_over_pdf = ls.Le * (cos_l * cos_x / (r2 * ls.pdf_area));
    out.pdf_solid_angle = ls.pdf_area * r2 / cos_l;
    return true;
}

namespace {
/// Follows a ray to its next front-facing hit; false when it escapes or meets a back face.
bool next_hit(const TraceScene &scene, const Point3 &origin, const Vector3 &d, std::uint32_t from, double time, SurfacePoint &hit) {
    if (!scene.intersect(origin, d, from, time, hit)) return false;
    return glm::dot(d, hit.n) < 0;
}

}  // namespace

RGB radiance_path(const TraceScene &scene, const IntegratorOptions &o, const PathStart &start, Rng &rng) {
    RGB L(0.0), beta(1.0);
    Point3 origin = start.origin;
    Vector3 d = start.direction;
    std::uint32_t from = start.from_patch;
    for (int bounce = 0;; ++bounce) {
        SurfacePoint x;
        if (!next_hit(scene, origin, d, from, start.time, x)) break;
        if (bounce == 0 && start.count_direct_emission) L += beta * scene.Le(x.patch);
        const Phong &brdf = scene.brdf(x.patch);
        if (brdf.black()) break;
        const Frame frame = Frame::from_normal(x.n);
        const Vector3 wo = frame.to_local(-d);
        // Direct light: one sample on one light; the pixel's strata at the first bounce.
        DirectSample ds;
        const Point2 u_light = bounce == 0 && start.light_u ? *start.light_u : Point2(rng.uniform(), rng.uniform());
        if (sample_direct(scene, x, start.time, u_light, rng.uniform(), ds))
            L += beta * brdf.eval(wo, frame.to_local(ds.wi)) * ds.Le_G_over_pdf;
        if (!depth_left(o, bounce + 1)) break;
        // The lecture's choice of interaction; absorption ends the path (Russian roulette).
        const PhongSample s = brdf.sample(wo, rng.uniform(), {rng.uniform(), rng.uniform()});
        if (s.lobe == PhongSample::Lobe::absorbed) break;
        beta *= s.lobe_weight;
        d = frame.to_world(s.wi);
        origin = scene.lifted(x);
        from = x.patch;
    }
    return L;
}

RGB radiance_naive(const TraceScene &scene, const IntegratorOptions &o, const PathStart &start, Rng &rng) {
    RGB L(0.0), beta(1.0);
    Point3 origin = start.origin;
    Vector3 d = start.direction;
    std::uint32_t from = start.from_patch;
    for (int bounce = 0;; ++bounce) {
        SurfacePoint x;
        if (!next_hit(scene, origin, d, from, start.time, x)) break;
        if (bounce > 0 || start.count_direct_emission) L += beta * scene.Le(x.patch);
        const Phong &brdf = scene.brdf(x.patch);
        if (brdf.black() || !depth_left(o, bounce + 1)) break;
        const Frame frame = Frame::from_normal(x.n);
        const PhongSample s = brdf.sample(frame.to_local(-d), rng.uniform(), {rng.uniform(), rng.uniform()});
        if (s.lobe == PhongSample::Lobe::absorbed) break;
        beta *= s.lobe_weight;
        d = frame.to_world(s.wi);
        origin = scene.lifted(x);
        from = x.patch;
    }
    return L;
}

RGB radiance_path_mis(const TraceScene &scene, const IntegratorOptions &o, const PathStart &start, Rng &rng) {
    RGB L(0.0), beta(1.0);
    Point3 origin = start.origin;
    Vector3 d = start.direction;
    std::uint32_t from = start.from_patch;
    double brdf_pdf = 0;  // solid-angle density of the last BRDF-sampled direction
    SurfacePoint previous;
    for (int bounce = 0;; ++bounce) {
        SurfacePoint x;
        if (!next_hit(scene, origin, d, from, start.time, x)) break;
        const RGB Le = scene.Le(x.patch);
        if (Le != RGB(0.0)) {
            if (bounce == 0) {
                if (start.count_direct_emission) L += beta * Le;
            } else {
                // Reached by BRDF sampling: weigh against the light sample that could have found it.
                const double r2 = glm::dot(x.p - previous.p, x.p - previous.p);
                const double light_pdf = scene.light_pdf(x.patch) * r2 / -glm::dot(d, x.n);
                L += beta * Le * power_heuristic(brdf_pdf, light_pdf);
            }
        }
        const Phong &brdf = scene.brdf(x.patch);
        if (brdf.black()) break;
        const Frame frame = Frame::from_normal(x.n);
        const Vector3 wo = frame.to_local(-d);
        DirectSample ds;
        const Point2 u_light = bounce == 0 && start.light_u ? *start.light_u : Point2(rng.uniform(), rng.uniform());
        if (sample_direct(scene, x, start.time, u_light, rng.uniform(), ds)) {
            const Vector3 wi = frame.to_local(ds.wi);
            L += beta * brdf.eval(wo, wi) * ds.Le_G_over_pdf * power_heuristic(ds.pdf_solid_angle, brdf.pdf(wo, wi));
        }
        if (!depth_left(o, bounce + 1)) break;
        const PhongSample s = brdf.sample(wo, rng.uniform(), {rng.uniform(), rng.uniform()});
        if (s.lobe == PhongSample::Lobe::absorbed || s.pdf <= 0) break;
        beta *= s.mixture_weight;
        brdf_pdf = s.pdf;
        previous = x;
        d = frame.to_world(s.wi);
        origin = scene.lifted(x);
        from = x.patch;
    }
    return L;
}

}  // namespace lambert::pathtrace
