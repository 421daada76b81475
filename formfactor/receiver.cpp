// The exact point-to-visible-polygon factor (receiver.h).
#include "formfactor/receiver.h"

#include "formfactor/analytic.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace lambert::formfactor {

namespace {

double signed_area(const Point2 *p, std::size_t n) {
    double a = 0;
    for (std::size_t k = 0, l = n - 1; k < n; l = k++) a += p[l].x * p[k].y - p[k].x * p[l].y;
    return 0.5 * a;
}

}  // namespace

Receiver::Receiver(std::span<const Point3> polygon, const Normal3 &normal, const Plane &outer_plane) : n_(normal) {
    clip(polygon, outer_plane, 0.0, J_);
    if (J_.n < 3) return;
    o_ = J_.v[0];
    u_ = glm::normalize(J_.v[1] - J_.v[0]);
    v_ = glm::cross(n_, u_);
    d_ = glm::dot(n_, o_);
    for (int k = 0; k < J_.n; ++k) J2_.push_back(to_plane(J_.v[k]));
    area_ = signed_area(J2_.data(), J2_.size());
    snap_ = 1e-12 * std::sqrt(std::abs(area_));
    centroid_ = Point3(0.0);
    for (int k = 0; k < J_.n; ++k) centroid_ += J_.v[k] / double(J_.n);
}

double Receiver::visible_factor(const Point3 &x, const Normal3 &nx, std::span<const std::uint32_t> occluders, const PatchGeometry &g,
                                bool *shadowed) {
    if (shadowed) *shadowed = false;
    const double dx = glm::dot(n_, x) - d_;
    if (dx <= 0) return 0;
    if (occluders.empty()) return analytic::contour_sum(x, nx, J_.span());
    // The cone from x over J: a plane through x and each edge, and J's own plane.
    std::array<Plane, 33> cone;
    int nc = 0;
    for (int k = 0, l = J_.n - 1; k < J_.n; l = k++) {
        Vector3 normal = glm::cross(J_.v[l] - x, J_.v[k] - x);
        const double len = glm::length(normal);
        if (len <= 0) continue;
        normal /= len;
        if (glm::dot(normal, centroid_ - x) < 0) normal = -normal;
        cone[nc++] = {normal, glm::dot(normal, x)};
    }
    cone[nc++] = {n_, d_};
    verts_.assign(J2_.begin(), J2_.end());
    pieces_.assign(1, {0, static_cast<std::uint32_t>(J2_.size())});
    bool hidden = false;
    Polygon3 buffers[2];
    solids_.clear();
    for (std::uint32_t occluder : occluders) {
        // A convex solid (PatchGeometry::solid_corners) casts its outline's shadow once, for all
        // its patches, where it lies wholly between x and J's plane (solid_shadow).
        if (const int shell = g.shell[occluder]; shell >= 0 && !g.solid_corners[static_cast<std::size_t>(shell)].empty()) {
            const auto seen = std::find_if(solids_.begin(), solids_.end(), [&](const auto &e) { return e.first == shell; });
            if (seen != solids_.end() && seen->second) continue;  // its outline is cast already
            if (seen == solids_.end()) {
                const bool whole = solid_shadow(x, dx, g, shell);
                solids_.push_back({shell, whole});
                if (whole) {
                    if (cast(shadowed, hidden)) continue;
                    return 0;
                }
            }
        }
        // Clip to the cone, ping-ponging between two buffers (the first clip reads the patch).
        std::span<const Point3> in = g.polygon(occluder);
        Polygon3 *out = &buffers[0];
        for (int k = 0; k < nc && in.size() >= 3; ++k) {
            clip(in, cone[k], 0.0, *out);
            in = out->span();
            out = out == &buffers[0] ? &buffers[1] : &buffers[0];
        }
        const Polygon3 &a = *(out == &buffers[0] ? &buffers[1] : &buffers[0]);
        if (a.n < 3) continue;
        // Central projection from x onto J's plane: p ↦ x + (p − x) dx / (dx − d(p)); inside
        // the cone, 0 < d(p) < dx, so the shadow lands inside J.
        // A corner as far from J's plane as x is can only be x's own level on a cone plane through
        // x: an occluder in patch i's plane, seen edge-on, which hides nothing (shaft culling drops
        // those before they get here; this keeps the division finite).
        shadow_.clear();
        bool edge_on = false;
        for (int k = 0; k < a.n && !edge_on; ++k) {
            const double dp = glm::dot(n_, a.v[k]) - d_;
            edge_on = !(dx - dp > 0);
            if (edge_on) break;
            const Point2 q = to_plane(x + (a.v[k] - x) * (dx / (dx - dp)));
            if (shadow_.empty() || glm::length(q - shadow_.back()) > snap_) shadow_.push_back(q);
        }
        if (edge_on) continue;
        while (shadow_.size() > 1 && glm::length(shadow_.front() - shadow_.back()) <= snap_) shadow_.pop_back();
        if (!cast(shadowed, hidden)) return 0;
    }
    if (!hidden) return analytic::contour_sum(x, nx, J_.span());
    double sum = 0;
    for (const Piece &p : pieces_) {
        lifted_.resize(p.count);
        for (std::uint32_t k = 0; k < p.count; ++k) lifted_[k] = o_ + verts_[p.first + k].x * u_ + verts_[p.first + k].y * v_;
        sum += analytic::contour_sum(x, nx, lifted_);
    }
    return std::max(0.0, sum);
}

bool Receiver::cast(bool *shadowed, bool &hidden) {
    if (shadow_.size() < 3) return true;
    const double area = signed_area(shadow_.data(), shadow_.size());
    if (std::abs(area) <= 1e-14 * area_) return true;  // seen edge-on
    if (area < 0) std::reverse(shadow_.begin(), shadow_.end());
    shadow_lo_ = shadow_hi_ = shadow_[0];
    for (const Point2 &q : shadow_) shadow_lo_ = glm::min(shadow_lo_, q), shadow_hi_ = glm::max(shadow_hi_, q);
    subtract();
    hidden = true;
    if (shadowed) *shadowed = true;
    return !pieces_.empty();
}

bool Receiver::solid_shadow(const Point3 &x, double dx, const PatchGeometry &g, int shell) {
    // From a point outside a convex solid, the segments to J that it blocks are those through its
    // projection, the convex hull of its corners' projections (the union of its faces' shadows);
    // where every corner lies strictly between x's level and J's plane, the projection is finite
    // and whatever it hides of J, it hides in front of J. Otherwise its patches go one by one.
    const std::vector<Plane> &planes = g.shell_planes[static_cast<std::size_t>(shell)];
    const double eps = 1e-9 * g.scene_diagonal;
    if (std::none_of(planes.begin(), planes.end(), [&](const Plane &h) { return h.side(x) > eps; })) return false;
    const std::vector<Point3> &corners = g.solid_corners[static_cast<std::size_t>(shell)];
    std::array<Point2, PatchGeometry::kMaxSolidCorners> p;
    for (std::size_t k = 0; k < corners.size(); ++k) {
        const double dp = glm::dot(n_, corners[k]) - d_;
        if (!(dp > eps && dx - dp > eps)) return false;
        p[k] = to_plane(x + (corners[k] - x) * (dx / (dx - dp)));
    }
    shadow_.resize(corners.size() + 1);
    shadow_.resize(static_cast<std::size_t>(convex_hull(p.data(), static_cast<int>(corners.size()), shadow_.data())));
    // Corners closer than the snap distance are merged, as clip2 does.
    std::size_t w = 0;
    for (std::size_t k = 0; k < shadow_.size(); ++k)
        if (w == 0 || glm::length(shadow_[k] - shadow_[w - 1]) > snap_) shadow_[w++] = shadow_[k];
    shadow_.resize(w);
    while (shadow_.size() > 1 && glm::length(shadow_.front() - shadow_.back()) <= snap_) shadow_.pop_back();
    // A shadow that misses J casts nothing (as a face clipped away by the cone).
    if (shadow_.size() >= 3) {
        shadow_lo_ = shadow_hi_ = shadow_[0];
        for (const Point2 &q : shadow_) shadow_lo_ = glm::min(shadow_lo_, q), shadow_hi_ = glm::max(shadow_hi_, q);
        if (disjoint(J2_.data(), J2_.size())) shadow_.clear();
    }
    return true;
}

/// The part of a convex polygon where side(q) > 0. Corners closer than the snap distance
/// to the one before are dropped: a cut through a corner would otherwise leave a zero-length
/// edge, whose undefined direction breaks the separating-axis test.
template <class Side>
void Receiver::clip2(const std::vector<Point2> &in, Side side, std::vector<Point2> &out) const {
    out.clear();
    const std::size_t n = in.size();
    auto push = [&](const Point2 &q) {
        if (out.empty() || glm::length(q - out.back()) > snap_) out.push_back(q);
    };
    double s_prev = side(in[n - 1]);
    for (std::size_t k = 0; k < n; ++k) {
        const Point2 &p = in[(k + n - 1) % n], &q = in[k];
        const double s = side(q);
        if ((s > 0) != (s_prev > 0)) push(p + (s_prev / (s_prev - s)) * (q - p));
        if (s > 0) push(q);
        s_prev = s;
    }
    while (out.size() > 1 && glm::length(out.front() - out.back()) <= snap_) out.pop_back();
}

/// pieces_ minus the convex shadow_ (counter-clockwise): each piece that overlaps it is cut
/// along the shadow's edges; the parts outside are kept, the part inside dropped.
void Receiver::subtract() {
    next_verts_.clear();
    next_pieces_.clear();
    const std::size_t ns = shadow_.size();
    for (const Piece &piece : pieces_) {
        const Point2 *p = verts_.data() + piece.first;
        if (disjoint(p, piece.count)) {
            emit(p, piece.count);
            continue;
        }
        current_.assign(p, p + piece.count);
        for (std::size_t e = 0, l = ns - 1; e < ns && current_.size() >= 3; l = e++) {
            const Point2 a = shadow_[l], d = shadow_[e] - shadow_[l];
            auto inside = [&](const Point2 &q) { return d.x * (q.y - a.y) - d.y * (q.x - a.x); };
            clip2(current_, [&](const Point2 &q) { return -inside(q); }, outside_);
            if (outside_.size() >= 3) emit(outside_.data(), outside_.size());
            clip2(current_, inside, kept_);
            std::swap(current_, kept_);
        }
    }
    std::swap(verts_, next_verts_);
    std::swap(pieces_, next_pieces_);
}

/// Separating-axis test of a convex piece against the shadow (edges of either).
bool Receiver::disjoint(const Point2 *p, std::size_t n) const {
    Point2 lo = p[0], hi = p[0];
    for (std::size_t k = 1; k < n; ++k) lo = glm::min(lo, p[k]), hi = glm::max(hi, p[k]);
    if (hi.x <= shadow_lo_.x || hi.y <= shadow_lo_.y || lo.x >= shadow_hi_.x || lo.y >= shadow_hi_.y) return true;
    const std::size_t ns = shadow_.size();
    for (std::size_t e = 0, l = ns - 1; e < ns; l = e++) {
        const Point2 a = shadow_[l], d = shadow_[e] - shadow_[l];
        bool any_inside = false;
        for (std::size_t k = 0; k < n && !any_inside; ++k) any_inside = d.x * (p[k].y - a.y) - d.y * (p[k].x - a.x) > 0;
        if (!any_inside) return true;
    }
    for (std::size_t e = 0, l = n - 1; e < n; l = e++) {
        const Point2 a = p[l], d = p[e] - p[l];
        bool any_inside = false;
        for (std::size_t k = 0; k < ns && !any_inside; ++k) any_inside = d.x * (shadow_[k].y - a.y) - d.y * (shadow_[k].x - a.x) > 0;
        if (!any_inside) return true;
    }
    return false;
}

void Receiver::emit(const Point2 *p, std::size_t n) {
    if (signed_area(p, n) <= 1e-14 * area_) return;  // a sliver left by a cut along an edge
    next_pieces_.push_back({static_cast<std::uint32_t>(next_verts_.size()), static_cast<std::uint32_t>(n)});
    next_verts_.insert(next_verts_.end(), p, p + n);
}

void shaft_occluders(const PatchGeometry &g, std::span<const Point3> region, const Plane &receiver_plane,
                     std::span<const Point3> receiver, std::span<const std::uint32_t> candidates, std::vector<std::uint32_t> &out) {
    out.clear();
    if (candidates.empty()) return;
    Polygon3 front;
    clip(region, receiver_plane, 0.0, front);
    Shaft shaft;
    if (front.n < 3 || !shaft.build(front.span(), receiver)) return;
    for (std::uint32_t k : candidates)
        if (shaft.reaches(g.polygon(k))) out.push_back(k);
}

}  // namespace lambert::formfactor
