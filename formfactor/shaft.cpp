#include "formfactor/shaft.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace lambert::formfactor {

void clip(std::span<const Point3> polygon, const Plane &h, double offset, Polygon3 &out) {
    out.n = 0;
    const std::size_t n = polygon.size();
    if (n == 0) return;
    if (n + 1 > out.v.size()) throw std::logic_error("clip: polygon of more than 31 corners");
    // A corner on the plane would come out twice (as itself and as an intersection): corners
    // within a relative 1e-12 of the one before are dropped, so no edge has zero length.
    auto push = [&](const Point3 &q, double scale) {
        if (out.n == 0 || glm::length(q - out.v[out.n - 1]) > 1e-12 * scale) out.v[out.n++] = q;
    };
    // Wholly on one side (most calls): nothing, or the polygon itself. With every corner kept, the
    // test above drops exactly the corners equal to the one before.
    bool all_in = true, all_out = true;
    for (const Point3 &q : polygon) {
        const bool in = h.side(q) - offset > 0;
        all_in &= in, all_out &= !in;
    }
    if (all_out) return;
    if (all_in) {
        for (const Point3 &q : polygon)
            if (out.n == 0 || q != out.v[out.n - 1]) out.v[out.n++] = q;
        while (out.n > 1 && glm::length(out.v[0] - out.v[out.n - 1]) <= 1e-12 * glm::length(out.v[0] - out.v[1])) --out.n;
        return;
    }
    double s_prev = h.side(polygon[n - 1]) - offset;
    for (std::size_t k = 0; k < n; ++k) {
        const Point3 &p = polygon[(k + n - 1) % n], &q = polygon[k];
        const double s = h.side(q) - offset, scale = glm::length(q - p);
        if ((s > 0) != (s_prev > 0)) push(p + (s_prev / (s_prev - s)) * (q - p), scale);
        if (s > 0) push(q, scale);
        s_prev = s;
    }
    while (out.n > 1 && glm::length(out.v[0] - out.v[out.n - 1]) <= 1e-12 * glm::length(out.v[0] - out.v[1])) --out.n;
}

bool front_part(std::span<const Point3> polygon, const Plane &h, std::vector<Polygon3> &out, Polygon3 *front) {
    out.clear();
    Polygon3 clipped;
    double size = 0;
    for (const Point3 &p : polygon) size = std::max(size, glm::length(p - polygon[0]));
    if (std::all_of(polygon.begin(), polygon.end(), [&](const Point3 &p) { return h.side(p) >= -1e-12 * size; })) {
        Polygon3 whole;  // corners on the plane (a shared edge, up to rounding) cut nothing off
        whole.n = static_cast<int>(polygon.size());
        std::copy(polygon.begin(), polygon.end(), whole.v.begin());
        out.push_back(whole);
        if (front) clip(polygon, h, 0.0, *front);
        return true;
    }
    clip(polygon, h, 0.0, clipped);
    if (front) *front = clipped;
    if (clipped.n >= 3) fan(clipped.span(), out);
    return false;
}

int convex_hull(Point2 *points, int n, Point2 *out) {
    std::sort(points, points + n, [](const Point2 &a, const Point2 &b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    auto cross = [](const Point2 &a, const Point2 &b, const Point2 &c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); };
    auto turns_left = [&](const Point2 &a, const Point2 &b, const Point2 &c) { return cross(a, b, c) > 0; };
    if (n == 0) return 0;
    // Each point between the ends takes one chain, by its side of the line through the ends: the
    // chains' own turn tests, rounded differently, could otherwise both keep a point that lies
    // within rounding of that line, and the chains would hold more than n + 1 corners.
    const Point2 first = points[0], last = points[n - 1];
    int m = 0;
    for (int k = 0; k < n; ++k) {  // the lower chain
        if (k != 0 && k != n - 1 && !(cross(first, last, points[k]) < 0)) continue;
        while (m >= 2 && !turns_left(out[m - 2], out[m - 1], points[k])) --m;
        out[m++] = points[k];
    }
    for (int k = n - 2, lower = m + 1; k >= 0; --k) {  // the upper, back to the first
        if (k != 0 && !(cross(first, last, points[k]) > 0)) continue;
        while (m >= lower && !turns_left(out[m - 2], out[m - 1], points[k])) --m;
        out[m++] = points[k];
    }
    return std::max(0, m - 1);  // the first corner came round again
}

void fan(std::span<const Point3> polygon, std::vector<Polygon3> &out) {
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
        Polygon3 t;
        t.n = 3;
        t.v[0] = polygon[0], t.v[1] = polygon[k], t.v[2] = polygon[k + 1];
        if (glm::length(vector_area(t.span())) > 0) out.push_back(t);
    }
}

Region Region::of(std::span<const Point3> polygon, double fraction) {
    Region r;
    r.corners.n = static_cast<int>(polygon.size());
    std::copy(polygon.begin(), polygon.end(), r.corners.v.begin());
    r.fraction = fraction;
    return r;
}

std::array<Region, 4> split(const Region &r) {
    const auto &c = r.corners.v;
    const Point3 m01 = 0.5 * (c[0] + c[1]), m12 = 0.5 * (c[1] + c[2]);
    std::array<Region, 4> out;
    if (r.corners.n == 3) {
        const Point3 m20 = 0.5 * (c[2] + c[0]);
        out = {Region::of(std::array{c[0], m01, m20}), Region::of(std::array{m01, c[1], m12}), Region::of(std::array{m20, m12, c[2]}),
               Region::of(std::array{m01, m12, m20})};
    } else {
        const Point3 m23 = 0.5 * (c[2] + c[3]), m30 = 0.5 * (c[3] + c[0]);
        const Point3 centre = 0.25 * (c[0] + c[1] + c[2] + c[3]);
        out = {Region::of(std::array{c[0], m01, centre, m30}), Region::of(std::array{m01, c[1], m12, centre}),
               Region::of(std::array{centre, m12, c[2], m23}), Region::of(std::array{m30, centre, m23, c[3]})};
    }
    const double total = glm::length(vector_area(r.corners.span()));
    for (Region &child : out) child.fraction = total > 0 ? r.fraction * glm::length(vector_area(child.corners.span())) / total : 0;
    return out;
}

bool Shaft::build(std::span<const Point3> a, std::span<const Point3> b) {
    count_ = 0;
    if (a.size() < 3 || b.size() < 3) return false;
    std::array<Point3, 64> points{};
    std::size_t m = 0;
    for (const Point3 &p : a) points[m++] = p;
    for (const Point3 &p : b) points[m++] = p;
    lo_ = hi_ = points[0];
    for (std::size_t k = 1; k < m; ++k) lo_ = glm::min(lo_, points[k]), hi_ = glm::max(hi_, points[k]);
    const double scale = glm::length(hi_ - lo_);
    tolerance_ = 1e-9 * scale;
    // A candidate plane is a facet when every corner is on one side of it (within the tolerance);
    // it is oriented so that the corners are inside.
    auto try_plane = [&](Vector3 normal, const Point3 &on) {
        const double len = glm::length(normal);
        if (len <= 1e-12 * scale * scale) return;
        normal /= len;
        Plane h{normal, glm::dot(normal, on)};
        double lo = 0, hi = 0;
        for (std::size_t k = 0; k < m; ++k) {
            const double s = h.side(points[k]);
            lo = std::min(lo, s), hi = std::max(hi, s);
        }
        if (lo < -tolerance_ && hi > tolerance_) return;  // corners on both sides: not a facet
        if (hi <= tolerance_ && lo >= -tolerance_) return;  // every corner on it: the hull is flat
        if (hi <= tolerance_) h = {-h.n, -h.d};
        for (int k = 0; k < count_; ++k)
            if (glm::dot(planes_[k].n, h.n) > 1 - 1e-12 && std::abs(planes_[k].d - h.d) <= tolerance_) return;
        planes_[count_++] = h;
    };
    for (const auto &[p, q] : {std::pair{a, b}, std::pair{b, a}}) {
        try_plane(vector_area(p), p[0]);
        for (std::size_t e = 0; e < p.size(); ++e) {
            const Point3 &e0 = p[e], &e1 = p[(e + 1) % p.size()];
            for (const Point3 &c : q) try_plane(glm::cross(e1 - e0, c - e0), e0);
        }
    }
    return count_ >= 4;
}

Shaft Shaft::widened(double margin) const {
    Shaft s = *this;
    for (int k = 0; k < count_; ++k) s.planes_[k].d -= margin;
    s.lo_ -= Vector3(margin), s.hi_ += Vector3(margin);
    s.tolerance_ = 0;
    return s;
}

bool Shaft::excludes_box(const Point3 &lo, const Point3 &hi) const {
    for (int axis = 0; axis < 3; ++axis)
        if (lo[axis] >= hi_[axis] - tolerance_ || hi[axis] <= lo_[axis] + tolerance_) return true;
    for (int k = 0; k < count_; ++k) {
        const Plane &h = planes_[k];
        const Point3 far(h.n.x > 0 ? hi.x : lo.x, h.n.y > 0 ? hi.y : lo.y, h.n.z > 0 ? hi.z : lo.z);
        if (h.side(far) <= tolerance_) return true;
    }
    return false;
}

bool Shaft::reaches(std::span<const Point3> polygon) const {
    // Only the planes that some corner lies behind (within the tolerance) cut the polygon: the
    // points clipping leaves are convex combinations of its corners, inside every other plane's
    // half-space. Most candidates lie wholly inside all but a few.
    std::array<int, 64> cutting;
    int cuts = 0;
    for (int k = 0; k < count_; ++k) {
        bool inside = false, outside = false;
        for (const Point3 &p : polygon) (planes_[k].side(p) > tolerance_ ? inside : outside) = true;
        if (!inside) return false;
        if (outside) cutting[cuts++] = k;
    }
    Polygon3 buffers[2];
    std::span<const Point3> in = polygon;
    for (int c = 0; c < cuts; ++c) {
        Polygon3 &out = buffers[c % 2];
        clip(in, planes_[cutting[c]], tolerance_, out);
        if (out.n < 3) return false;
        in = out.span();
    }
    return glm::length(vector_area(in)) > tolerance_ * tolerance_;
}

PolygonBvh::PolygonBvh(const std::vector<std::array<Point3, 4>> &corners, const std::vector<int> &count,
                       const std::vector<std::uint8_t> &include)
    : corners_(corners), count_(count) {
    std::vector<Point3> lo(corners.size()), hi(corners.size()), centre(corners.size());
    for (std::uint32_t i = 0; i < corners.size(); ++i) {
        if (!include.empty() && !include[i]) continue;
        lo[i] = hi[i] = corners[i][0];
        for (int k = 1; k < count[i]; ++k) lo[i] = glm::min(lo[i], corners[i][k]), hi[i] = glm::max(hi[i], corners[i][k]);
        centre[i] = 0.5 * (lo[i] + hi[i]);
        items_.push_back(i);
    }
    const std::size_t n = items_.size();
    if (n == 0) return;
    nodes_.reserve(2 * n);
    nodes_.push_back({});
    struct Task {
        std::uint32_t node, first, count;
    };
    std::vector<Task> stack{{0, 0, static_cast<std::uint32_t>(n)}};
    while (!stack.empty()) {
        const Task t = stack.back();
        stack.pop_back();
        Node &node = nodes_[t.node];
        node.lo = lo[items_[t.first]], node.hi = hi[items_[t.first]];
        Point3 clo = centre[items_[t.first]], chi = clo;
        for (std::uint32_t k = t.first; k < t.first + t.count; ++k) {
            node.lo = glm::min(node.lo, lo[items_[k]]), node.hi = glm::max(node.hi, hi[items_[k]]);
            clo = glm::min(clo, centre[items_[k]]), chi = glm::max(chi, centre[items_[k]]);
        }
        if (t.count <= 4) {
            node.first = t.first, node.count = t.count;
            std::sort(items_.begin() + t.first, items_.begin() + t.first + t.count);
            continue;
        }
        const Vector3 extent = chi - clo;
        const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
        const std::uint32_t half = t.count / 2;
        std::nth_element(items_.begin() + t.first, items_.begin() + t.first + half, items_.begin() + t.first + t.count,
                         [&](std::uint32_t p, std::uint32_t q) {
                             return centre[p][axis] < centre[q][axis] || (centre[p][axis] == centre[q][axis] && p < q);
                         });
        const auto child = static_cast<std::uint32_t>(nodes_.size());
        node.first = child, node.count = 0;  // `node` is not used after the push_backs below
        nodes_.push_back({});
        nodes_.push_back({});
        stack.push_back({child, t.first, half});
        stack.push_back({child + 1, t.first + half, t.count - half});
    }
}

template <class Skip, class Visit>
bool PolygonBvh::traverse(Skip skip, Visit visit) const {
    if (nodes_.empty()) return false;
    std::array<std::uint32_t, 128> stack;
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node &node = nodes_[stack[--top]];
        if (skip(node)) continue;
        if (node.count == 0) {
            stack[top++] = node.first;
            stack[top++] = node.first + 1;
            continue;
        }
        for (std::uint32_t k = node.first; k < node.first + node.count; ++k)
            if (visit(items_[k])) return true;
    }
    return false;
}

void PolygonBvh::collect(const Shaft &shaft, std::uint32_t skip_a, std::uint32_t skip_b, std::vector<std::uint32_t> &out) const {
    const std::size_t start = out.size();
    traverse([&](const Node &node) { return shaft.excludes_box(node.lo, node.hi); },
             [&](std::uint32_t p) {
                 if (p != skip_a && p != skip_b && shaft.reaches({corners_[p].data(), static_cast<std::size_t>(count_[p])})) out.push_back(p);
                 return false;
             });
    std::sort(out.begin() + static_cast<std::ptrdiff_t>(start), out.end());
}

bool PolygonBvh::reaches_beyond(const Plane &h, double offset) const {
    return traverse(
        [&](const Node &node) {  // the box's farthest corner in front of the plane is at most `offset` in front
            const Point3 far{h.n.x > 0 ? node.hi.x : node.lo.x, h.n.y > 0 ? node.hi.y : node.lo.y, h.n.z > 0 ? node.hi.z : node.lo.z};
            return h.side(far) <= offset;
        },
        [&](std::uint32_t p) {
            for (int c = 0; c < count_[p]; ++c)
                if (h.side(corners_[p][c]) > offset) return true;
            return false;
        });
}

}  // namespace lambert::formfactor
