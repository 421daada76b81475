// Bidirectional path tracing (Veach & Guibas 1995; Veach's thesis ch. 10; pbrt-v3 §16.3).
//
// A camera subpath z₀ z₁ … (z₀ the lens point or the start point, z₁ its first hit) and a
// light subpath y₀ y₁ … (y₀ on a light chosen by power, y₁ along a cosine-distributed
// direction) are traced to absorption; then every pair (s light vertices, t camera vertices)
// is joined by a shadow ray between z_{t−1} and y_{s−1}: s = 0 when z_{t−1} lies on a light,
// t = 1 when y_{s−1} is joined to the lens point z₀ (light tracing: the contribution lands on
// another pixel, so it is splatted onto the film). Each joined path x₀ … x_k (k = s + t − 1) is
// weighed by the power heuristic over the strategies that could have made it, from the
// densities of its vertices sampled from either side (area measure): p_fwd(x_i) from x_{i−1},
// p_rev(x_i) from x_{i+1}. The lens point is drawn the same way by every strategy, so its own
// density cancels; the camera's density of x₁ is that of a uniform film point, mapped through
// dA_film/dω = d_f²/cos³θ (CameraModel::project). A path that starts on a surface (per-patch
// estimates) has no film to splat on: there the strategies need t ≥ 2.
#include "core/frame.h"
#include "core/sampling.h"
#include "pathtrace/integrator.h"

#include <vector>

namespace lambert::pathtrace {

namespace {
struct Vertex {
    SurfacePoint x;
    Vector3 wo{0.0};        // unit, toward the previous vertex of its own subpath
    RGB beta{1.0};          // throughput up to this vertex (its own scattering not included)
    double pdf_fwd = 0;     // area density of this vertex, sampled from the previous one
    double pdf_rev = 0;     // area density of this vertex, sampled from the next one
};

double to_area(double pdf_solid_angle, const Vertex &from, const Vertex &to) {
    const Vector3 d = to.x.p - from.x.p;
    const double r2 = glm::dot(d, d);
    return r2 > 0 ? pdf_solid_angle * std::abs(glm::dot(to.x.n, d)) / (r2 * std::sqrt(r2)) : 0.0;
}

Vector3 unit(const Vector3 &v) { return glm::normalize(v); }

/// BRDF density at v of sampling the direction toward `to`, having arrived from `from`.
double brdf_pdf(const TraceScene &scene, const Vertex &v, const Vector3 &to_from, const Vector3 &to_next) {
    const Frame f = Frame::from_normal(v.x.n);
    return scene.brdf(v.x.patch).pdf(f.to_local(to_from), f.to_local(to_next));
}
RGB brdf_eval(const TraceScene &scene, const Vertex &v, const Vector3 &to_from, const Vector3 &to_next) {
    const Frame f = Frame::from_normal(v.x.n);
    return scene.brdf(v.x.patch).eval(f.to_local(to_from), f.to_local(to_next));
}

/// Extends `path` from its last vertex along `d` (chosen with solid-angle density pdf_dir)
/// until absorption, with the BRDF's mixture sampling. (z₀'s densities come out meaningless,
/// pdf_dir 0 for the camera ray and a lens point without a normal, and are never read: no
/// strategy needs t < 1.)
void random_walk(const TraceScene &scene, const IntegratorOptions &o, std::vector<Vertex> &path, Point3 origin, Vector3 d,
                 std::uint32_t from, double pdf_dir, RGB beta, double time, Rng &rng) {
    for (int bounce = 0;; ++bounce) {
        Vertex v;
        if (!scene.intersect(origin, d, from, time, v.x) || glm::dot(d, v.x.n) >= 0) return;
        v.wo = -d;
        v.beta = beta;
        Vertex &prev = path.back();
        v.pdf_fwd = to_area(pdf_dir, prev, v);
        path.push_back(v);
        const Vertex &cur = path.back();
        const Phong &brdf = scene.brdf(cur.x.patch);
        if (brdf.black() || !depth_left(o, bounce + 1)) return;
        const Frame frame = Frame::from_normal(cur.x.n);
        const Vector3 wo = frame.to_local(cur.wo);
        const PhongSample s = brdf.sample(wo, rng.uniform(), {rng.uniform(), rng.uniform()});
        if (s.lobe == PhongSample::Lobe::absorbed || s.pdf <= 0) return;
        // The density of going back the other way, for the vertex before this one.
        Vertex &before = path[path.size() - 2];
        before.pdf_rev = to_area(brdf.pdf(s.wi, wo), cur, before);
        beta *= s.mixture_weight;
        pdf_dir = s.pdf;
        d = frame.to_world(s.wi);
        origin = scene.lifted(cur.x);
        from = cur.x.patch;
    }
}
}  // namespace

RGB radiance_bdpt(const TraceScene &scene, const IntegratorOptions &o, const PathStart &start, Rng &rng) {
    thread_local std::vector<Vertex> camera, light;
    camera.clear();
    light.clear();
    // z₀: the camera (or the start point); its own density never enters a weight (t ≥ 2).
    Vertex z0;
    z0.x.p = start.origin;
    z0.x.n = start.camera ? Normal3(0.0) : Normal3(0.0, 0.0, 1.0);  // a lens point is not lifted off anything
    z0.x.patch = start.from_patch;
    camera.push_back(z0);
    random_walk(scene, o, camera, start.origin, start.direction, start.from_patch, 0.0, RGB(1.0), start.time, rng);
    const CameraModel *lens = start.splats ? start.camera : nullptr;
    const double film_density = lens ? 1.0 / lens->film_area() : 0.0;
    // The camera's area density of z₁: a uniform film point, through dA_film/dω and dω/dA.
    auto camera_density = [&](const Vertex &x) {
        Point2 film;
        double J = 0;
        if (!lens || !lens->project(x.x.p, z0.x.p, film, J)) return 0.0;
        const Vector3 d = x.x.p - z0.x.p;
        const double r2 = glm::dot(d, d);
        return film_density * J * std::abs(glm::dot(x.x.n, d)) / (r2 * std::sqrt(r2));
    };
    if (lens && camera.size() > 1) camera[1].pdf_fwd = camera_density(camera[1]);
    const int min_camera_vertex = lens ? 1 : 2;  // the lowest t' another strategy may have

    // y₀ on a light, by power; y₁ along a cosine-distributed direction.
    if (scene.has_lights()) {
        const Point2 u = start.light_u ? *start.light_u : Point2(rng.uniform(), rng.uniform());
        const LightSample ls = scene.sample_light(rng.uniform(), u, start.time);
        Vertex y0;
        y0.x = ls.point;
        y0.pdf_fwd = ls.pdf_area;
        y0.beta = RGB(1.0 / ls.pdf_area);
        light.push_back(y0);
        const Vector3 local = warp::square_to_cosine_hemisphere({rng.uniform(), rng.uniform()});
        const double pdf_dir = warp::square_to_cosine_hemisphere_pdf(local);
        if (pdf_dir > 0) {
            const Vector3 d = Frame::from_normal(ls.point.n).to_world(local);
            // β₁ = Le · cos θ / (pdf_area · pdf_dir) = E / pdf_area for Le = E/π.
            random_walk(scene, o, light, scene.lifted(ls.point), d, ls.point.patch, pdf_dir,
                        y0.beta * ls.Le * (local.z / pdf_dir), start.time, rng);
        }
    }

    RGB L(0.0);
    const int n_camera = static_cast<int>(camera.size()), n_light = static_cast<int>(light.size());
    thread_local std::vector<double> pf, pr;  // per vertex of the joined path x₀ … x_k
    for (int t = lens ? 1 : 2; t <= n_camera; ++t) {
        for (int s = t == 1 ? 1 : 0; s <= n_light; ++s) {
            const int k = s + t - 1;
            if (o.max_depth > 0 && k > o.max_depth) continue;
            if (s == 0 && t == 2 && !start.count_direct_emission) continue;
            const Vertex &z = camera[t - 1];
            RGB C(0.0);
            Vector3 w(0.0);  // z → y
            double dist2 = 0;
            Point2 splat_at;
            if (t == 1) {
                // Light tracing: y_{s−1} seen through the lens point z₀.
                const Vertex &y = light[s - 1];
                double J = 0;
                if (!lens->project(y.x.p, z.x.p, splat_at, J)) continue;
                const Vector3 d = y.x.p - z.x.p;
                dist2 = glm::dot(d, d);
                w = d / std::sqrt(dist2);
                const double cos_y = -glm::dot(y.x.n, w);
                if (cos_y <= 0) continue;
                const RGB fy = s == 1 ? scene.Le(y.x.patch) : brdf_eval(scene, y, y.wo, -w);
                C = fy * y.beta * (cos_y / dist2 * J);
                if (C == RGB(0.0) || !scene.visible(z.x, y.x, start.time)) continue;
            } else if (s == 0) {
                C = z.beta * scene.Le(z.x.patch);
            } else {
                const Vertex &y = light[s - 1];
                const Vector3 d = y.x.p - z.x.p;
                dist2 = glm::dot(d, d);
                if (!(dist2 > 0) || y.x.patch == z.x.patch) continue;
                w = d / std::sqrt(dist2);
                const double cos_z = glm::dot(z.x.n, w), cos_y = -glm::dot(y.x.n, w);
                if (cos_z <= 0 || cos_y <= 0) continue;
                const RGB fz = brdf_eval(scene, z, z.wo, w);
                const RGB fy = s == 1 ? scene.Le(y.x.patch) : brdf_eval(scene, y, y.wo, -w);
                C = z.beta * fz * fy * y.beta * (cos_z * cos_y / dist2);
                if (C == RGB(0.0) || !scene.visible(z.x, y.x, start.time)) continue;
            }
            if (C == RGB(0.0)) continue;

            // Densities of the joined path, with the four that the join changes recomputed.
            pf.assign(k + 1, 0.0);
            pr.assign(k + 1, 0.0);
            for (int i = 0; i < t; ++i) pf[i] = camera[i].pdf_fwd, pr[i] = camera[i].pdf_rev;
            for (int i = t; i <= k; ++i) pf[i] = light[k - i].pdf_rev, pr[i] = light[k - i].pdf_fwd;
            if (t == 1) {
                const Vertex &y = light[s - 1];
                pf[1] = camera_density(y);
                if (s >= 2) pf[2] = to_area(brdf_pdf(scene, y, -w, y.wo), y, light[s - 2]);
            } else if (s == 0) {
                pr[k] = scene.light_pdf(z.x.patch);
                if (t >= 3) {
                    const Vertex &before = camera[t - 2];
                    const Vector3 to_before = unit(before.x.p - z.x.p);
                    pr[k - 1] = to_area(std::max(0.0, glm::dot(z.x.n, to_before)) * kInvPi, z, before);
                }
            } else {
                const Vertex &y = light[s - 1];
                pf[t] = to_area(brdf_pdf(scene, z, z.wo, w), z, y);
                if (s >= 2) pf[t + 1] = to_area(brdf_pdf(scene, y, -w, y.wo), y, light[s - 2]);
                pr[t - 1] = s == 1 ? to_area(-glm::dot(y.x.n, w) * kInvPi, y, z) : to_area(brdf_pdf(scene, y, y.wo, -w), y, z);
                if (t >= 3) pr[t - 2] = to_area(brdf_pdf(scene, z, w, z.wo), z, camera[t - 2]);
            }
            // Power heuristic: Σ over the other strategies of (p_other / p_this)².
            double sum = 0, r = 1;
            for (int i = t - 1; i >= min_camera_vertex; --i) {  // x_i joins the light subpath (t' = i)
                r *= pf[i] > 0 ? pr[i] / pf[i] : 0.0;
                sum += r * r;
            }
            r = 1;
            for (int i = t; i <= k; ++i) {  // x_i joins the camera subpath
                r *= pr[i] > 0 ? pf[i] / pr[i] : 0.0;
                sum += r * r;
            }
            if (t == 1) start.splats->add(splat_at, C / (1 + sum));
            else L += C / (1 + sum);
        }
    }
    return L;
}

}  // namespace lambert::pathtrace
