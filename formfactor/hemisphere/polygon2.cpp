#include "formfactor/hemisphere/polygon2.h"

#include "formfactor/hemisphere/tolerances.h"

#include <algorithm>
#include <numbers>
#include <stdexcept>

namespace lambert::formfactor::hemisphere {

Line line_through(const Point2 &p, const Point2 &q) {
    const Vector2 d = q - p;
    const double len = glm::length(d);
    Line l{-d.y / len, d.x / len, 0};
    l.c = -(l.a * p.x + l.b * p.y);
    return l;
}

void Polygon2::push(const Point2 &p, int t) {
    if (n == kCorners) throw std::length_error("hemisphere: a visible fragment of more than 64 corners");
    v[n] = p, tag[n++] = t;
}

void copy(const Polygon2 &from, Polygon2 &to) {
    to.n = from.n;
    std::copy(from.v.begin(), from.v.begin() + from.n, to.v.begin());
    std::copy(from.tag.begin(), from.tag.begin() + from.n, to.tag.begin());
}

Extent extent_of(const Point2 *p, int n) {
    Extent e{p[0], p[0]};
    for (int k = 1; k < n; ++k) e.lo = glm::min(e.lo, p[k]), e.hi = glm::max(e.hi, p[k]);
    return e;
}

bool sliver(const Polygon2 &p) {
    if (p.n < 3) return true;
    Point2 lo = p.v[0], hi = p.v[0];
    double r2 = glm::dot(p.v[0], p.v[0]);
    for (int k = 1; k < p.n; ++k) lo = glm::min(lo, p.v[k]), hi = glm::max(hi, p.v[k]), r2 = std::min(r2, glm::dot(p.v[k], p.v[k]));
    const double diagonal = glm::length(hi - lo);
    return 2 * std::abs(signed_area(p)) <= kRelEps * diagonal * (1 + std::sqrt(r2));
}

double tolerance(const Polygon2 &p) {
    double scale = 1;
    for (int k = 0; k < p.n; ++k) scale = std::max(scale, std::abs(p.v[k].x) + std::abs(p.v[k].y));
    return kRelEps * scale;
}

int split(const Polygon2 &p, double eps, const Line &line, int line_tag, Polygon2 &front, Polygon2 &back, Cut *cut) {
    front.n = back.n = 0;
    std::array<double, Polygon2::kCorners> s;
    std::array<int, Polygon2::kCorners> c;
    bool any_front = false, any_back = false;
    for (int k = 0; k < p.n; ++k) {
        s[k] = line.side(p.v[k]);
        c[k] = s[k] > eps ? 1 : (s[k] < -eps ? -1 : 0);
        any_front |= c[k] > 0, any_back |= c[k] < 0;
    }
    if (!any_back) return 1;
    if (!any_front) return -1;
    int chord = 0;  // chord points found
    std::array<Point2, 2> chord_points{Point2(0.0), Point2(0.0)};
    for (int k = 0; k < p.n; ++k) {
        const int m = k + 1 == p.n ? 0 : k + 1;
        const int cp = c[k], cq = c[m], t = p.tag[k];
        if (cp > 0) {
            front.push(p.v[k], t);
            if (cq < 0) {
                const Point2 x = p.v[k] + (s[k] / (s[k] - s[m])) * (p.v[m] - p.v[k]);
                front.push(x, line_tag), back.push(x, t);
                if (chord < 2) chord_points[chord++] = x;
            }
        } else if (cp < 0) {
            back.push(p.v[k], t);
            if (cq > 0) {
                const Point2 x = p.v[k] + (s[k] / (s[k] - s[m])) * (p.v[m] - p.v[k]);
                back.push(x, line_tag), front.push(x, t);
                if (chord < 2) chord_points[chord++] = x;
            }
        } else {  // on the line: a corner of both
            front.push(p.v[k], cq < 0 ? line_tag : t);
            back.push(p.v[k], cq > 0 ? line_tag : t);
            if (chord < 2) chord_points[chord++] = p.v[k];
        }
    }
    if (cut) {
        cut->a = chord_points[0], cut->b = chord < 2 ? chord_points[0] : chord_points[1];
        int f = 0, b = 0;
        for (int k = 1; k < p.n; ++k) f = s[k] > s[f] ? k : f, b = s[k] < s[b] ? k : b;
        cut->front = p.v[f], cut->back = p.v[b];
    }
    return 0;
}

bool surely_solid(const Cut &cut, const Point2 &corner, const Box &box) {
    // The part is convex and holds the chord's ends and the corner. sliver() compares its doubled
    // area with kRelEps · diagonal · (1 + distance from the origin), both at most the fragment's
    // box's (2 |half| and |centre| + |half|, by their 1-norms); twice that, against rounding.
    const double diagonal = 2 * (box.half.x + box.half.y);
    const double radius = std::abs(box.centre.x) + std::abs(box.centre.y) + box.half.x + box.half.y;
    const Vector2 u = cut.b - cut.a, w = corner - cut.a;
    return std::abs(u.x * w.y - u.y * w.x) > 2 * kRelEps * diagonal * (1 + radius);
}

bool inside(const Polygon2 &q, const Point2 &p) {
    for (int m = 0; m < q.n; ++m) {
        const Point2 a = q.v[m], b = q.v[m + 1 == q.n ? 0 : m + 1];
        if ((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x) < 0) return false;
    }
    return true;
}

double contour(const Point2 *p, std::size_t n) {
    double sum = 0;
    for (std::size_t k = 0, l = n - 1; k < n; l = k++) {
        const Vector3 a(p[l], 1.0), b(p[k], 1.0);
        const Vector3 c = glm::cross(a, b);
        const double s = glm::length(c);
        if (s <= 0) continue;
        sum += angle_over_sine(s, glm::dot(a, b)) * c.z;
    }
    return sum / (2 * std::numbers::pi);
}

}  // namespace lambert::formfactor::hemisphere
