// Links of the hierarchical solver: their factors, their visibility, and the oracle (links.h).
#include "radiosity/links.h"

#include "core/hash.h"
#include "core/rng.h"
#include "formfactor/analytic.h"
#include "formfactor/quadrature.h"
#include "formfactor/shaft.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lambert::radiosity::hr {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The largest cos⁺(n, d') over the directions d' within δ of d, from sin δ and cos δ:
/// cos(θ − δ) = cos θ cos δ + sin θ sin δ, where θ = ∠(n, d) > δ (else 1).
double cos_max(const Normal3 &n, const Vector3 &d, double sin_delta, double cos_delta) {
    const double c = std::clamp(glm::dot(n, d), -1.0, 1.0);
    if (c >= cos_delta) return 1;
    return std::max(0.0, c * cos_delta + std::sqrt(1 - c * c) * sin_delta);
}

/// Σ over the patches of w_k cos⁺(n_k, d') for every d' with |d' − d| ≤ chord, from the axis
/// sums: n·d' ≤ Σ_a max(0, n_a) max(0, d'_a) + max(0, −n_a) max(0, −d'_a), |d'_a − d_a| ≤ chord.
double axis_bound(const AxisSums &s, const Vector3 &d, double chord) {
    double sum = 0;
    for (int a = 0; a < 3; ++a) {
        sum += s[2 * a] * std::clamp(d[a] + chord, 0.0, 1.0);
        sum += s[2 * a + 1] * std::clamp(chord - d[a], 0.0, 1.0);
    }
    return sum;
}

/// Whether some corner of the box [lo, hi] lies strictly in front of the plane through p with normal n.
bool box_in_front(const Point3 &lo, const Point3 &hi, const Point3 &p, const Normal3 &n, double tol) {
    const Point3 far(n.x > 0 ? hi.x : lo.x, n.y > 0 ? hi.y : lo.y, n.z > 0 ? hi.z : lo.z);
    return glm::dot(far - p, n) > tol;
}

bool polygon_in_front(std::span<const Point3> polygon, const Point3 &p, const Normal3 &n, double tol) {
    for (const Point3 &q : polygon)
        if (glm::dot(q - p, n) > tol) return true;
    return false;
}
}  // namespace

bool LinkBuilder::faces(NodeRef R, NodeRef S) const {
    const double tol = 1e-12 * (h_.radius(R) + h_.radius(S));
    if (!R.is_cluster() && !S.is_cluster()) {
        const Element &r = h_.elements[R.index()], &s = h_.elements[S.index()];
        return polygon_in_front(s.polygon(), r.centroid, r.normal, tol) && polygon_in_front(r.polygon(), s.centroid, s.normal, tol);
    }
    if (!R.is_cluster()) {
        const Element &r = h_.elements[R.index()];
        const Cluster &s = h_.clusters[S.index()];
        return box_in_front(s.lo, s.hi, r.centroid, r.normal, tol);
    }
    if (!S.is_cluster()) {
        const Cluster &r = h_.clusters[R.index()];
        const Element &s = h_.elements[S.index()];
        return box_in_front(r.lo, r.hi, s.centroid, s.normal, tol);
    }
    return true;
}

double LinkBuilder::cluster_bound(NodeRef R, NodeRef S) const {
    // ρ_R times the largest irradiance S can send to any point of R: P̂_S cos⁺_max / (π r_min²)
    // (the cosine at R only for an element; a cluster's patches may face S squarely).
    const Vector3 between = h_.centre(S) - h_.centre(R);
    const double dist = glm::length(between), reach = h_.radius(R) + h_.radius(S), gap = dist - reach;
    if (!(gap > 0)) return kInf;
    const Vector3 d = between / dist;
    // The directions from R to S lie within δ of d, sin δ = reach / dist; |d' − d| ≤ 2 sin(δ/2).
    const double sin_delta = std::min(1.0, reach / dist), cos_delta = std::sqrt(1 - sin_delta * sin_delta);
    const double chord = std::sqrt(2 - 2 * cos_delta);
    double cos_R = 1, rho_R, power_S;
    if (R.is_cluster()) {
        rho_R = h_.clusters[R.index()].rho_max;
    } else {
        const Element &e = h_.elements[R.index()];
        cos_R = cos_max(e.normal, d, sin_delta, cos_delta);
        rho_R = max_component(h_.rho[e.patch]);
    }
    if (S.is_cluster()) {
        power_S = axis_bound(h_.clusters[S.index()].power_sums, -d, chord);
    } else {
        const Element &e = h_.elements[S.index()];
        power_S = e.area * max_component(e.B) * cos_max(e.normal, -d, sin_delta, cos_delta);
    }
    return rho_R * cos_R * power_S / (kPi * gap * gap);
}

double LinkBuilder::centre_error(NodeRef R, NodeRef S) const {
    // Light carried point to point between the centres is off by the kernel's variation over
    // the two nodes: its cosines turn by up to δ and 1/r² changes by up to about 2 reach/dist.
    const double dist = glm::length(h_.centre(S) - h_.centre(R)), reach = h_.radius(R) + h_.radius(S);
    return 2 * reach < dist ? 2 * reach / dist : 1.0;
}

double LinkBuilder::error(NodeRef R, const Link &link) const {
    if (link.kind == LinkKind::element_element) return link.error_factor * max_component(h_.elements[link.source.index()].B);
    const double bound = cluster_bound(R, link.source);
    if (link.sight == Sight::full) return bound * centre_error(R, link.source);
    return link.error_factor > 0 ? bound * std::max(centre_error(R, link.source), double(link.error_factor)) : bound;
}

LinkBuilder::Decision LinkBuilder::split_choice(NodeRef R, NodeRef S) const {
    auto splittable = [&](NodeRef n) { return n.is_cluster() || h_.can_split(h_.elements[n.index()]); };
    const bool r = splittable(R), s = splittable(S);
    if (r && s) return h_.radius(R) >= h_.radius(S) ? Decision::split_receiver : Decision::split_source;
    if (r) return Decision::split_receiver;
    if (s) return Decision::split_source;
    return Decision::accept;
}

float LinkBuilder::visible_fraction(NodeRef R, NodeRef S, int rays, Sight &sight, double &sigma, std::uint64_t salt) const {
    // Stratified points on both ends (the patch chosen by area on a cluster, stratified too),
    // paired in shuffled order; the visible fraction weighted by the kernel cos cos / r², so
    // that factor × fraction is the visible factor, R = ∫∫ K V / ∫∫ K, as `hybrid` estimates it.
    Rng rng(options_.seed, hash(h_.key(R), h_.key(S), salt));
    const int n = stratified_count(rays);
    const int side = static_cast<int>(std::lround(std::sqrt(double(n))));
    thread_local std::vector<int> permutation;
    thread_local std::vector<Segment> segments;
    thread_local std::vector<double> K;
    thread_local std::vector<std::uint8_t> blocked;
    permutation.resize(n);
    segments.resize(n);
    K.resize(n);
    blocked.resize(n);
    for (int k = 0; k < n; ++k) permutation[k] = k;
    for (int k = n - 1; k > 0; --k) std::swap(permutation[k], permutation[rng.uniform_int(static_cast<std::uint32_t>(k + 1))]);
    auto point = [&](NodeRef node, int stratum) {
        const double u = (stratum % side + rng.uniform()) / side, v = (stratum / side + rng.uniform()) / side;
        const double w = (stratum + rng.uniform()) / n;
        return h_.sample(node, u, v, w);
    };
    const double lift = visibility_.epsilon();
    for (int k = 0; k < n; ++k) {
        const Hierarchy::SurfacePoint x = point(R, k), y = point(S, permutation[k]);
        const Vector3 xy = y.p - x.p;
        const double r2 = glm::dot(xy, xy), cx = glm::dot(x.n, xy), cy = -glm::dot(y.n, xy);
        K[k] = r2 > 0 && cx > 0 && cy > 0 ? cx * cy / (r2 * r2) : 0.0;
        segments[k] = {x.p + lift * x.n, y.p + lift * y.n, x.patch, y.patch};
    }
    visibility_.occluded(segments, blocked);
    int count = 0;
    double sum_K = 0, sum_KV = 0;
    for (int k = 0; k < n; ++k) {
        count += blocked[k];
        sum_K += K[k];
        if (!blocked[k]) sum_KV += K[k];
    }
    sigma = 0;
    if (count == 0) {
        sight = Sight::full;
        return 1;
    }
    if (count == n) {
        sight = Sight::none;
        sigma = 1.0 / n;  // a visible fraction below about 1/n is often missed by all n rays
        return 0;
    }
    sight = Sight::partial;
    const double p = double(count) / n;
    sigma = std::sqrt(p * (1 - p) / n);
    return static_cast<float>(sum_K > 0 ? sum_KV / sum_K : double(n - count) / n);
}

LinkBuilder::Outcome LinkBuilder::evaluate(NodeRef R, NodeRef S, double threshold) {
    Outcome out;
    if (!faces(R, S)) return out;
    if (R.is_cluster() || S.is_cluster()) {
        // The error of the centres' approximation first; where visibility is partial (or the
        // rays say hidden), the whole light the link may carry is in doubt.
        const double bound = cluster_bound(R, S), geometric = bound * centre_error(R, S);
        const Decision choice = split_choice(R, S);
        if (geometric > threshold && choice != Decision::accept) return Outcome{choice, {}, 0, false};
        Link &link = out.link;
        link.source = S;
        // Kept where every ray was blocked too (factor 0): the rays may have missed the gaps, and
        // the link must stay to be refined when its bound grows with the sources' exitance.
        double sigma;
        const float V = visible_fraction(R, S, options_.cluster_rays, link.sight, sigma);
        // What the link can err by: the centres' error where every ray passed; where some were
        // blocked, the whole light, or for an R that cannot split, the rays' noise (links.h).
        const double error = link.sight == Sight::full ? geometric : atomic(R) ? bound * std::max(centre_error(R, S), sigma) : bound;
        if (error > threshold && choice != Decision::accept) return Outcome{choice, {}, 0, false};
        out.blocked = link.sight == Sight::none;
        const Vector3 between = h_.centre(S) - h_.centre(R);
        const double r2 = glm::dot(between, between);
        const Vector3 d = between / std::sqrt(r2);
        const double G = V / (kPi * r2);
        if (!R.is_cluster()) {
            link.kind = LinkKind::element_cluster;
            link.factor = static_cast<float>(G * std::max(0.0, glm::dot(h_.elements[R.index()].normal, d)));
        } else if (!S.is_cluster()) {
            const Element &s = h_.elements[S.index()];
            link.kind = LinkKind::cluster_element;
            link.factor = static_cast<float>(G * s.area * std::max(0.0, -glm::dot(s.normal, d)));
        } else {
            link.kind = LinkKind::cluster_cluster;
            link.factor = static_cast<float>(G);
        }
        link.direction = {static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z)};
        out.decision = Decision::accept;
        link.error_factor = static_cast<float>(link.sight == Sight::full || !atomic(R) ? 0.0 : sigma);
        out.error = error;
        return out;
    }

    // Two elements: the unoccluded factor at R's 2 × 2 Gauss points, its spread over R.
    const Element &r = h_.elements[R.index()], &s = h_.elements[S.index()];
    const double B_S = max_component(s.B), rho = max_component(h_.rho[r.patch]);
    thread_local std::vector<quadrature::Node> nodes;
    quadrature::patch_rule(r.polygon(), 2, nodes);
    double F0 = 0;
    std::array<double, 4> f{};
    for (std::size_t k = 0; k < nodes.size(); ++k) {
        f[k] = analytic::point_to_polygon(nodes[k].x, r.normal, s.polygon(), s.normal);
        F0 += nodes[k].w * f[k];
    }
    // The spread: the factor at R's corners (pulled 1 % toward its centroid, off any edge R
    // shares with S) against the mean. Not at the Gauss points alone: those can be symmetric
    // about S (two squares face to face), where they all see the same and the corners do not.
    // Where neither end can split, the spread decides nothing and only feeds the error
    // estimate: the Gauss points' alone.
    const bool splittable = split_choice(R, S) != Decision::accept;
    double spread = 0;
    for (std::size_t k = 0; k < nodes.size(); ++k) spread = std::max(spread, std::abs(f[k] - F0));
    if (splittable)
        for (const Point3 &c : r.polygon()) {
            const double fc = analytic::point_to_polygon(c + 0.01 * (r.centroid - c), r.normal, s.polygon(), s.normal);
            spread = std::max(spread, std::abs(fc - F0));
        }
    auto too_coarse = [&](double factor) { return splittable && factor * B_S > threshold; };
    if (too_coarse(rho * spread)) return Outcome{split_choice(R, S), {}, 0, false};
    // The link's own factor, at the order `hybrid` takes for the pair's separation, over the part
    // of R in front of S's plane (f falls to 0 at that plane, a kink no rule over all of R sees).
    double F = F0;
    const int order = quadrature::separation_order(r.polygon(), r.centroid, s.polygon(), s.centroid);
    thread_local std::vector<formfactor::Polygon3> parts;
    const bool whole = formfactor::front_part(r.polygon(), {s.normal, glm::dot(s.normal, s.centroid)}, parts);
    if (order > 2 || !whole) {
        F = 0;
        for (const formfactor::Polygon3 &part : parts) {
            const double fraction = whole ? 1.0 : glm::length(vector_area(part.span())) / r.area;
            quadrature::patch_rule(part.span(), std::max(order, 2), nodes);
            for (const quadrature::Node &node : nodes)
                F += fraction * node.w * analytic::point_to_polygon(node.x, r.normal, s.polygon(), s.normal);
        }
    }
    spread = std::max(spread, std::abs(F - F0));
    if (too_coarse(rho * spread)) return Outcome{split_choice(R, S), {}, 0, false};
    Link &link = out.link;
    link.source = S;
    link.kind = LinkKind::element_element;
    double sigma;
    const float V = visible_fraction(R, S, options_.element_rays, link.sight, sigma);
    // A shadow's edge across R, or one that the rays missed: the whole factor is in doubt,
    // unless R cannot split (then its noise, below).
    if (link.sight != Sight::full && !atomic(R) && too_coarse(rho * F)) return Outcome{split_choice(R, S), {}, 0, false};
    out.blocked = link.sight == Sight::none;  // kept with factor 0, as above
    // A partly hidden link: more rays where its noise matters, as many as bring ρ F σ B_S down
    // to the threshold (B_S at least B_ref, the exitance a reflector gets before the sweeps
    // have lit it), up to 4 × the classification's: their 16 leave a visible fraction ±12 %
    // noisy, one sign per link, which is the whole error of a near, large link.
    float V_final = V;
    if (link.sight == Sight::partial) {
        const int n1 = stratified_count(options_.element_rays);
        const double worth = rho * F * std::max(B_S, options_.B_ref) / threshold;
        const double wanted = sigma * sigma * n1 * worth * worth;  // p (1 − p) (ρ F B / threshold)²
        const int extra = stratified_count(static_cast<int>(std::clamp(std::ceil(wanted) - n1, 0.0, 4.0 * n1)));
        if (wanted > n1) {
            Sight again;
            double sigma2;
            const float V2 = visible_fraction(R, S, extra, again, sigma2, 1);
            V_final = static_cast<float>((n1 * double(V) + extra * double(V2)) / (n1 + extra));
            sigma *= std::sqrt(double(n1) / (n1 + extra));
        }
    }
    const double error_factor = link.sight == Sight::full ? rho * spread : atomic(R) ? rho * std::max(spread, F * sigma) : rho * F;
    if (link.sight != Sight::full && too_coarse(error_factor)) return Outcome{split_choice(R, S), {}, 0, false};
    link.factor = static_cast<float>(F * V_final);
    link.error_factor = static_cast<float>(error_factor);
    out.decision = Decision::accept;
    out.error = error_factor * B_S;
    return out;
}

}  // namespace lambert::radiosity::hr
