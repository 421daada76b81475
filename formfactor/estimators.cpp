// The three sampling estimators of F_ij (formfactor.h); adaptive.cpp and hemisphere/ hold
// the two exact-visibility methods.
//
// pairs   F_ij ≈ (1/N) Σ_k A_j cosθ_x cosθ_y / (π r²) · V(x_k, y_k), x_k stratified on A_i,
//         y_k stratified on A_j and shuffled (the lecture's estimator). Its variance is infinite
//         for patches that share an edge or a vertex (the kernel ~ 1/r²).
// hybrid  F_ij = F_unoccluded · R: the unoccluded factor by Gauss points x_k on A_i and the exact
//         point-to-polygon factor (analytic.h), F_unoccluded = Σ_k w_k F(x_k → A_j), and the
//         visible fraction R = ∫∫ K V / ∫∫ K (K = cosθ_x cosθ_y / r²) by the ratio Σ K_m V_m / Σ K_m
//         over stratified point pairs: exact when nothing blocks (R = 1), bounded (R ∈ [0, 1]),
//         and accurate next to shared edges, where the pairs estimator's variance is infinite.
// rays    F_ij ≈ (hits on j) / N for N cosine-weighted rays from stratified points on A_i
//         (cosine weighting makes each ray carry 1/N of the energy leaving i).
// Standard errors: the i.i.d. formula, an upper bound for stratified sampling (equal-probability
// strata never increase the variance); for rays the binomial √(F(1−F)/N).
#include "formfactor/estimators.h"

#include "core/frame.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "formfactor/analytic.h"
#include "formfactor/quadrature.h"

#include <algorithm>
#include <cmath>

namespace lambert::formfactor {

int hybrid_order(const PatchGeometry &g, const PatchMesh &mesh, std::uint32_t i, std::uint32_t j) {
    return quadrature::separation_order(g.polygon(i), mesh.patches[i].centroid, g.polygon(j), mesh.patches[j].centroid);
}

namespace {

double kernel(const Point3 &x, const Normal3 &nx, const Point3 &y, const Normal3 &ny) {
    const Vector3 d = y - x;
    const double r2 = glm::dot(d, d);
    if (r2 <= 0) return 0;
    const double cx = glm::dot(nx, d), cy = -glm::dot(ny, d);
    if (cx <= 0 || cy <= 0) return 0;
    return cx * cy / (r2 * r2);  // cosθ_x cosθ_y / r²
}

int grid_side(int samples) { return std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(samples)) - 1e-9))); }

/// k × k stratified point pairs between patches i and j (the points on j shuffled against those
/// on i), the kernel K = cosθ_x cosθ_y / r² at each, and which of their shadow rays are blocked.
struct PairSamples {
    std::vector<double> K;
    std::vector<std::uint8_t> blocked;
};
PairSamples sample_pairs(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::uint32_t j, const Visibility &vis,
                         int k, Rng &rng) {
    const Patch &pi = mesh.patches[i], &pj = mesh.patches[j];
    const int n = k * k;
    std::vector<Point2> ux, uy;
    warp::stratified_2d(k, k, rng, ux);
    warp::stratified_2d(k, k, rng, uy);
    for (int m = n - 1; m > 0; --m) std::swap(uy[m], uy[rng.uniform_int(static_cast<std::uint32_t>(m + 1))]);
    PairSamples out{std::vector<double>(n), std::vector<std::uint8_t>(n)};
    std::vector<Segment> segments(n);
    const double lift = vis.epsilon();
    for (int m = 0; m < n; ++m) {
        const Point3 x = g.sample(i, ux[m]), y = g.sample(j, uy[m]);
        segments[m] = {x + lift * pi.normal, y + lift * pj.normal, i, j};
        out.K[m] = kernel(x, pi.normal, y, pj.normal);
    }
    vis.occluded(segments, out.blocked);
    return out;
}

Estimate pairs(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::uint32_t j, const Visibility &vis,
               const Options &o, Rng &rng, PairDebug *debug) {
    const int k = grid_side(o.samples), n = k * k;
    const PairSamples samples = sample_pairs(mesh, g, i, j, vis, k, rng);
    const double scale = mesh.patches[j].area * kInvPi;  // F_ij ≈ mean of A_j K V / π
    double sum = 0, sum2 = 0;
    int n_blocked = 0;
    for (int m = 0; m < n; ++m) {
        const double v = samples.blocked[m] ? 0.0 : scale * samples.K[m];
        n_blocked += samples.blocked[m];
        sum += v;
        sum2 += v * v;
    }
    const double mean = sum / n;
    const double var = n > 1 ? std::max(0.0, (sum2 - n * mean * mean) / (n - 1)) : 0.0;
    if (debug) {
        debug->samples = n;
        debug->blocked = n_blocked;
        debug->kernel_mean = mean;
        debug->kernel_std = std::sqrt(var);
    }
    return {mean, std::sqrt(var / n)};
}

Estimate hybrid(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::uint32_t j, const Visibility &vis,
                const Options &o, Rng &rng, PairDebug *debug) {
    const Patch &pi = mesh.patches[i], &pj = mesh.patches[j];
    // The unoccluded factor: Gauss points on A_i, exact point-to-polygon factor for A_j.
    const int order = hybrid_order(g, mesh, i, j);
    // Over the part of A_i in front of A_j's plane only (the integrand is 0 behind it): Gauss
    // points over the whole patch would step over the edge of that part.
    std::vector<Polygon3> parts;
    const bool whole = front_part(g.polygon(i), {pj.normal, glm::dot(pj.normal, pj.centroid)}, parts);
    const double area_i = glm::length(vector_area(g.polygon(i)));
    std::vector<quadrature::Node> nodes;
    double unoccluded = 0;
    for (const Polygon3 &part : parts) {
        quadrature::patch_rule(part.span(), order, nodes);
        const double fraction = whole ? 1.0 : glm::length(vector_area(part.span())) / area_i;
        for (const quadrature::Node &node : nodes)
            unoccluded += fraction * node.w * analytic::point_to_polygon(node.x, pi.normal, g.polygon(j), pj.normal);
    }
    // The visible fraction R = ∫∫ K V / ∫∫ K (K = cosθ_x cosθ_y / r²), so that F_ij = F_unoccluded · R
    // exactly; estimated by the ratio of sums over `samples` shadow rays per Gauss point (up to 16
    // points' worth) between stratified points of the two patches. R = 1 exactly when no ray is
    // blocked, and R ∈ [0, 1] always.
    const int k = grid_side(o.samples * std::min(order * order, 16)), n = k * k;
    const PairSamples samples = sample_pairs(mesh, g, i, j, vis, k, rng);
    const std::vector<double> &K = samples.K;
    const std::vector<std::uint8_t> &blocked = samples.blocked;
    double sum_K = 0;
    for (int m = 0; m < n; ++m) sum_K += K[m];
    int n_blocked = 0;
    double sum_KV = 0;
    for (int m = 0; m < n; ++m) {
        n_blocked += blocked[m];
        if (!blocked[m]) sum_KV += K[m];
    }
    double R = 1, se_R = 0;
    if (n_blocked > 0 && sum_K > 0) {
        R = sum_KV / sum_K;
        // Delta-method variance of a ratio of means.
        const double mean_K = sum_K / n;
        double s2 = 0;
        for (int m = 0; m < n; ++m) {
            const double z = (blocked[m] ? 0.0 : K[m]) - R * K[m];
            s2 += z * z;
        }
        se_R = std::sqrt(s2 / (n - 1) / n) / mean_K;
    }
    if (debug) {
        debug->quadrature_order = order;
        debug->samples = n;
        debug->blocked = n_blocked;
        debug->unoccluded = unoccluded;
    }
    return {unoccluded * R, unoccluded * se_R};
}

}  // namespace

Estimate estimate_pair(const PatchMesh &mesh, const PatchGeometry &geometry, std::uint32_t i, std::uint32_t j,
                       const Visibility &visibility, const Options &options, PairDebug *debug) {
    if (options.method == Method::adaptive) return adaptive_pair(mesh, geometry, i, j, options, debug).ij;
    if (options.method == Method::hemisphere) {
        RowDebug row_debug;
        row_debug.entry = j;
        const std::vector<RowEntry> row = hemisphere_row(mesh, geometry, i, options, &row_debug);
        if (debug) debug->regions = row_debug.regions, debug->refined = row_debug.refined, debug->how = row_debug.how;
        for (const RowEntry &e : row)
            if (e.j == j) return {e.F, e.E};
        return {};
    }
    if (!faces_each_other(mesh, geometry, i, j)) {
        if (debug) debug->culled = true;
        return {};
    }
    Options o = options;
    if (o.samples <= 0) o.samples = default_samples(o.method);
    Rng rng(o.seed, hash(i, j));
    if (o.method == Method::pairs) return pairs(mesh, geometry, i, j, visibility, o, rng, debug);
    return hybrid(mesh, geometry, i, j, visibility, o, rng, debug);
}

Estimate estimate_pair(const PatchMesh &mesh, std::uint32_t i, std::uint32_t j, const Visibility &visibility,
                       const Options &options, PairDebug *debug) {
    if (options.method == Method::rays) {
        const PatchGeometry geometry(mesh);
        for (const RowEntry &e : shoot_row(mesh, geometry, i, visibility, options))
            if (e.j == j) return {e.F, e.E};
        return {};
    }
    return estimate_pair(mesh, PatchGeometry(mesh), i, j, visibility, options, debug);
}

std::vector<Ray> shooting_rays(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, double lift, const Options &options) {
    const int k = grid_side(options.samples > 0 ? options.samples : default_samples(Method::rays)), n = k * k;
    Rng rng(options.seed, hash(i));
    std::vector<Point2> up, ud;
    warp::stratified_2d(k, k, rng, up);
    warp::stratified_2d(k, k, rng, ud);
    for (int m = n - 1; m > 0; --m) std::swap(ud[m], ud[rng.uniform_int(static_cast<std::uint32_t>(m + 1))]);
    const Patch &pi = mesh.patches[i];
    const Frame frame = Frame::from_normal(pi.normal);
    std::vector<Ray> rays(n);
    for (int m = 0; m < n; ++m)
        rays[m] = {g.sample(i, up[m]) + lift * pi.normal,
                   frame.to_world(warp::square_to_cosine_hemisphere(ud[m])), i};
    return rays;
}

std::vector<RowEntry> shoot_row(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const Visibility &vis,
                                const Options &options) {
    const std::vector<Ray> rays = shooting_rays(mesh, g, i, vis.epsilon(), options);
    const int n = static_cast<int>(rays.size());
    std::vector<Hit> hits(n);
    vis.closest_hits(rays, hits);
    // Count hits per patch in a per-thread table, touching only the patches hit.
    thread_local std::vector<std::uint32_t> counts;
    if (counts.size() < mesh.radiating_patches) counts.assign(mesh.radiating_patches, 0);
    std::vector<std::uint32_t> touched;
    for (int m = 0; m < n; ++m) {
        const Hit &h = hits[m];
        // Credited to radiating patches hit on their front; a back or an obstruction blocks.
        if (h.patch < mesh.radiating_patches && glm::dot(rays[m].direction, mesh.patches[h.patch].normal) < 0)
            if (counts[h.patch]++ == 0) touched.push_back(h.patch);
    }
    std::sort(touched.begin(), touched.end());
    std::vector<RowEntry> row;
    row.reserve(touched.size());
    for (std::uint32_t j : touched) {
        const double F = static_cast<double>(counts[j]) / n;
        row.push_back({j, F, std::sqrt(F * (1 - F) / n)});
        counts[j] = 0;
    }
    return row;
}

std::vector<RowEntry> compute_row(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const Visibility &vis,
                                  const Options &options, std::pair<std::uint32_t, std::uint32_t> lumped) {
    if (options.method == Method::rays) return shoot_row(mesh, g, i, vis, options);
    if (options.method == Method::hemisphere) return hemisphere_row(mesh, g, i, options, nullptr, lumped);
    std::vector<RowEntry> row;
    if (options.method == Method::adaptive) {
        for (std::uint32_t j = i + 1; j < mesh.radiating_patches; ++j) {
            if (!faces_each_other(mesh, g, i, j)) continue;
            check_interrupt();
            const SymmetricEstimate e = adaptive_pair(mesh, g, i, j, options, nullptr);
            if (e.ij.value != 0 || e.ij.std_error != 0) row.push_back({j, e.ij.value, e.ij.std_error, e.ji.value, e.ji.std_error});
        }
        return row;
    }
    for (std::uint32_t j = 0; j < mesh.radiating_patches; ++j) {
        if (!faces_each_other(mesh, g, i, j)) continue;
        check_interrupt();  // rows of many pairs at many samples take seconds
        const Estimate e = estimate_pair(mesh, g, i, j, vis, options, nullptr);
        if (e.value != 0 || e.std_error != 0) row.push_back({j, e.value, e.std_error});
    }
    return row;
}

}  // namespace lambert::formfactor
