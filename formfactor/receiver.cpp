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
    whole_pieces();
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
    return pieces_factor(x, nx);
}

double Receiver::pieces_factor(const Point3 &x, const Normal3 &nx) {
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
    subtract_shadow();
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
    hull_shadow(p.data(), static_cast<int>(corners.size()));
    // A shadow that misses J casts nothing (as a face clipped away by the cone).
    if (shadow_.size() >= 3) {
        shadow_box();
        if (disjoint(J2_.data(), J2_.size())) shadow_.clear();
    }
    return true;
}

void Receiver::hull_shadow(Point2 *points, int n) {
    shadow_.resize(static_cast<std::size_t>(n) + 1);
    shadow_.resize(static_cast<std::size_t>(convex_hull(points, n, shadow_.data())));
    // Corners closer than the snap distance are merged, as clip2 does.
    std::size_t w = 0;
    for (std::size_t k = 0; k < shadow_.size(); ++k)
        if (w == 0 || glm::length(shadow_[k] - shadow_[w - 1]) > snap_) shadow_[w++] = shadow_[k];
    shadow_.resize(w);
    while (shadow_.size() > 1 && glm::length(shadow_.front() - shadow_.back()) <= snap_) shadow_.pop_back();
}

bool Receiver::lit_part(std::span<const Point3> region, std::span<const std::uint32_t> occluders, const PatchGeometry &g) {
    whole_pieces();
    if (empty()) return false;
    // A corner on J's plane (a fin's foot on the base it stands on) sees J edge on: its shadows
    // are their limits from just above it (foot_shadow). Where the region reaches behind J's
    // plane, no umbra is claimed.
    std::array<double, 32> height{};
    const double flat = 1e-9 * std::sqrt(area_);
    for (std::size_t k = 0; k < region.size(); ++k) {
        height[k] = glm::dot(n_, region[k]) - d_;
        if (!(height[k] > -flat)) return true;
    }
    auto shadow_from = [&](std::size_t c, std::span<const Point3> blocker) {
        if (height[c] > flat) project_from(region[c], height[c], blocker);
        else foot_shadow(region[c], blocker);
    };
    std::vector<int> solids, faces, shells;  // those cast already; the convex shells tried for holding the region
    const double eps = 1e-9 * g.scene_diagonal;
    for (const std::uint32_t k : occluders) {
        // A region inside a convex shell (a floor patch under a block that stands on it, the
        // block's bottom a cap) sees nothing outside it, and what is inside is seen from nowhere
        // outside: a segment between the two crosses the shell's surface, through a face, or
        // through a cap that no segment crosses or a face in its plane blocks
        // (PatchGeometry::shell_caps). Outside: no part within all of the shell's planes.
        if (const int shell = g.shell[k]; shell >= 0 && !g.shell_planes[static_cast<std::size_t>(shell)].empty() &&
                                          std::find(shells.begin(), shells.end(), shell) == shells.end()) {
            shells.push_back(shell);
            const std::vector<Plane> &planes = g.shell_planes[static_cast<std::size_t>(shell)];
            // p within the shell, and where it lies in one of its planes (a cap: the floor under
            // a block), `other` on that plane's inner side: p faces into the shell.
            auto inside = [&](std::span<const Point3> p, std::span<const Point3> other) {
                for (const Plane &h : planes) {
                    bool on = true;
                    for (const Point3 &q : p) {
                        const double side = h.side(q);
                        if (side > eps) return false;
                        on = on && side >= -eps;
                    }
                    if (on && std::any_of(other.begin(), other.end(), [&](const Point3 &q) { return h.side(q) > eps; })) return false;
                }
                return true;
            };
            auto outside = [&](std::span<const Point3> p) {  // nothing of p within the shell (p clipped to each plane's inner side)
                Polygon3 buffers[2];
                std::span<const Point3> in = p;
                for (std::size_t m = 0; m < planes.size() && in.size() >= 3; ++m) {
                    clip(in, Plane{-planes[m].n, -planes[m].d}, eps, buffers[m % 2]);
                    in = buffers[m % 2].span();
                }
                return in.size() < 3;
            };
            if ((inside(region, J_.span()) && outside(J_.span())) || (inside(J_.span(), region) && outside(region))) return false;
        }
        // A convex solid's umbra: the intersection of its shadows from the corners (slab_shadow),
        // where every corner lies outside it above J's plane; else its faces go one by one.
        if (const int shell = g.shell[k]; shell >= 0 && !g.solid_corners[static_cast<std::size_t>(shell)].empty()) {
            if (std::find(solids.begin(), solids.end(), shell) != solids.end()) continue;
            bool whole = true;
            for (std::size_t c = 0; c < region.size() && whole; ++c) {
                whole = height[c] > flat && slab_shadow(region[c], height[c], g, shell, occluders);
                if (!whole) break;
                if (c == 0) umbra_ = shadow_;
                else intersect_umbra();
            }
            if (whole) {
                solids.push_back(shell);
                if (!cast_umbra()) return false;
                continue;
            }
        }
        std::span<const Point3> blocker = g.polygon(k);
        if (const int f = g.face[k]; f >= 0) {
            if (std::find(faces.begin(), faces.end(), f) != faces.end()) continue;
            faces.push_back(f);
            blocker = g.face_polygon[static_cast<std::size_t>(f)];
        }
        for (std::size_t c = 0; c < region.size(); ++c) {
            shadow_from(c, blocker);
            if (c == 0) umbra_ = shadow_;
            else intersect_umbra();
        }
        if (!cast_umbra()) return false;
    }
    return true;
}

double Receiver::lit_factor(const Point3 &x, const Normal3 &nx) {
    return glm::dot(n_, x) - d_ > 0 ? pieces_factor(x, nx) : 0;
}

template <class Integrand>
double Receiver::separation_rule(const Region &r, Integrand &&f) {
    Point3 c(0.0);
    for (const Point3 &p : r.corners.span()) c += p / double(r.corners.n);
    quadrature::patch_rule(r.corners.span(), quadrature::separation_order(r.corners.span(), c, J_.span(), centroid_), nodes_);
    double sum = 0;
    for (const quadrature::Node &node : nodes_) sum += node.w * f(node.x);
    return sum * r.fraction;
}

void Receiver::whole_pieces() {
    verts_.assign(J2_.begin(), J2_.end());
    pieces_.assign(1, {0, static_cast<std::uint32_t>(J2_.size())});
}

double Receiver::lit_bound(const Region &r, const Normal3 &nx, std::span<const std::uint32_t> occluders, const PatchGeometry &g) {
    if (!lit_part(r.corners.span(), occluders, g)) return 0;
    return separation_rule(r, [&](const Point3 &x) { return lit_factor(x, nx); });
}

std::optional<double> Receiver::penumbra_bound(const Region &r, const Normal3 &nx, std::span<const std::uint32_t> occluders,
                                               const PatchGeometry &g) {
    if (empty()) return 0.0;
    const std::span<const Point3> region = r.corners.span();
    std::array<double, 32> height{};
    double lowest = 1e300;
    for (std::size_t k = 0; k < region.size(); ++k) lowest = std::min(lowest, height[k] = glm::dot(n_, region[k]) - d_);
    if (!(lowest > 1e-9 * std::sqrt(area_))) return std::nullopt;
    whole_pieces();
    bool cut = false;
    Polygon3 above;
    for (const std::uint32_t k : occluders) {
        clip(g.polygon(k), Plane{n_, d_}, 0.0, above);  // what lies behind J's plane blocks nothing
        if (above.n < 3) continue;
        hull_points_.clear();
        for (int m = 0; m < above.n; ++m) {
            const double db = std::max(0.0, glm::dot(n_, above.v[m]) - d_);
            if (!(db < lowest * (1 - 1e-9))) return std::nullopt;  // its shadow from the lowest corner is unbounded
            for (std::size_t c = 0; c < region.size(); ++c)
                hull_points_.push_back(to_plane(region[c] + (above.v[m] - region[c]) * (height[c] / (height[c] - db))));
        }
        hull_shadow(hull_points_.data(), static_cast<int>(hull_points_.size()));
        if (shadow_.size() < 3) continue;
        shadow_box();
        if (disjoint(J2_.data(), J2_.size())) continue;
        subtract();
        cut = true;
        if (pieces_.empty()) break;
    }
    if (!cut) return 0.0;
    return separation_rule(r, [&](const Point3 &x) {
        return glm::dot(n_, x) - d_ > 0 ? std::max(0.0, analytic::contour_sum(x, nx, J_.span()) - pieces_factor(x, nx)) : 0.0;
    });
}

void Receiver::project_from(const Point3 &c, double dc, std::span<const Point3> p) {
    shadow_.clear();
    // Only the part between J's plane and c's level can block a segment from c to J; leaving out
    // a hair below c's level (which would project to infinity) only shrinks the shadow.
    Polygon3 above, below;
    clip(p, Plane{n_, d_}, 0.0, above);
    if (above.n < 3) return;
    clip(above.span(), Plane{-n_, -(d_ + dc)}, 1e-6 * dc, below);
    for (int k = 0; k < below.n; ++k) {
        const double dp = glm::dot(n_, below.v[k]) - d_;
        const Point2 q = to_plane(c + (below.v[k] - c) * (dc / (dc - dp)));
        if (shadow_.empty() || glm::length(q - shadow_.back()) > snap_) shadow_.push_back(q);
    }
    while (shadow_.size() > 1 && glm::length(shadow_.front() - shadow_.back()) <= snap_) shadow_.pop_back();
    if (shadow_.size() < 3) return shadow_.clear();
    const double area = signed_area(shadow_.data(), shadow_.size());
    if (std::abs(area) <= 1e-14 * area_) return shadow_.clear();  // seen edge on
    if (area < 0) std::reverse(shadow_.begin(), shadow_.end());
}

bool Receiver::slab_shadow(const Point3 &c, double dc, const PatchGeometry &g, int shell, std::span<const std::uint32_t> occluders) {
    const std::vector<Plane> &planes = g.shell_planes[static_cast<std::size_t>(shell)];
    const double eps = 1e-9 * g.scene_diagonal;
    auto outside = [&](const Point3 &p) { return std::any_of(planes.begin(), planes.end(), [&](const Plane &h) { return h.side(p) > eps; }); };
    if (!outside(c)) return false;
    // Where J lies in one of the solid's planes facing out of it (a patch of its face, a lid
    // on it), the outline would hide J itself: declined. J's points within the solid otherwise
    // (the floor under a block that stands on it, in the plane of its cap, facing in) are
    // hidden from c: the segment from c outside to such a point crosses the solid's surface,
    // through a face, or a cap that no segment crosses or a face in its plane blocks.
    for (const Plane &h : planes)
        if (glm::dot(h.n, n_) > 0 && std::all_of(J_.span().begin(), J_.span().end(), [&](const Point3 &q) { return std::abs(h.side(q)) <= eps; }))
            return false;
    // The solid's part between J's plane and a hair below c's level is convex, and its corners
    // are among those of its patches clipped to that slab; the patches in the shaft stand in for
    // all of them (fewer corners give a smaller hull, inside the true shadow).
    hull_points_.clear();
    Polygon3 above, below;
    for (const std::uint32_t k : occluders) {
        if (g.shell[k] != shell) continue;
        clip(g.polygon(k), Plane{n_, d_}, -eps, above);
        if (above.n < 3) continue;
        clip(above.span(), Plane{-n_, -(d_ + dc)}, 1e-6 * dc, below);
        for (int m = 0; m < below.n; ++m) {
            const double dp = std::max(0.0, glm::dot(n_, below.v[m]) - d_);
            hull_points_.push_back(to_plane(c + (below.v[m] - c) * (dc / (dc - dp))));
        }
    }
    hull_shadow(hull_points_.data(), static_cast<int>(hull_points_.size()));
    if (shadow_.size() < 3) shadow_.clear();
    return true;
}

void Receiver::foot_shadow(const Point3 &c, std::span<const Point3> p) {
    shadow_.clear();
    // The polygon's points on J's plane, where it rises from there: its foot [a, b].
    const double flat = 1e-9 * std::sqrt(area_);
    std::array<Point2, 2> foot;
    int found = 0;
    bool rises = false;
    for (std::size_t k = 0, n = p.size(); k < n; ++k) {
        const Point3 &v = p[k], &w = p[(k + 1) % n];
        const double dv = glm::dot(n_, v) - d_, dw = glm::dot(n_, w) - d_;
        rises |= dv > flat;
        Point2 q;
        if (std::abs(dv) <= flat) q = to_plane(v);
        else if ((dv > flat && dw < -flat) || (dv < -flat && dw > flat)) q = to_plane(v + (w - v) * (dv / (dv - dw)));
        else continue;
        if (found == 0) foot[found++] = q;
        else if (found == 1 && glm::length(q - foot[0]) > snap_) foot[found++] = q;
        else if (found == 2) {  // keep the two farthest apart (the points are collinear)
            if (glm::length(q - foot[0]) > glm::length(foot[1] - foot[0])) foot[1] = q;
            else if (glm::length(q - foot[1]) > glm::length(foot[1] - foot[0])) foot[0] = q;
        }
    }
    if (found < 2 || !rises) return;
    // Behind the foot from c, as far as J reaches: the rays from c through a and b, beyond them.
    const Point2 c2 = to_plane(c), a = foot[0], b = foot[1];
    const double side = (a.x - c2.x) * (b.y - c2.y) - (a.y - c2.y) * (b.x - c2.x);
    if (std::abs(side) <= snap_ * glm::length(b - a)) return;  // c on the foot's line
    Point2 lo = J2_[0], hi = J2_[0];
    for (const Point2 &q : J2_) lo = glm::min(lo, q), hi = glm::max(hi, q);
    const double reach = 2 * (glm::length(hi - lo) + glm::length(c2 - lo));
    const Point2 fa = a + (a - c2) * (reach / glm::length(a - c2)), fb = b + (b - c2) * (reach / glm::length(b - c2));
    shadow_ = {a, fa, fb, b};
    if (signed_area(shadow_.data(), shadow_.size()) < 0) std::reverse(shadow_.begin(), shadow_.end());
}

void Receiver::intersect_umbra() {
    if (shadow_.size() < 3) umbra_.clear();
    for (std::size_t e = 0, l = shadow_.size() - 1; e < shadow_.size() && umbra_.size() >= 3; l = e++) {
        const Point2 a = shadow_[l], d = shadow_[e] - shadow_[l];
        clip2(umbra_, [&](const Point2 &q) { return d.x * (q.y - a.y) - d.y * (q.x - a.x); }, kept_);
        std::swap(umbra_, kept_);
    }
    if (umbra_.size() < 3) umbra_.clear();
}

bool Receiver::cast_umbra() {
    if (umbra_.size() < 3 || signed_area(umbra_.data(), umbra_.size()) <= 1e-14 * area_) return true;
    shadow_ = umbra_;
    subtract_shadow();
    return !pieces_.empty();
}

void Receiver::shadow_box() {
    shadow_lo_ = shadow_hi_ = shadow_[0];
    for (const Point2 &q : shadow_) shadow_lo_ = glm::min(shadow_lo_, q), shadow_hi_ = glm::max(shadow_hi_, q);
}

void Receiver::subtract_shadow() {
    shadow_box();
    subtract();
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
