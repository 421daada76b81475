// The two hierarchies of the hierarchical solver: clusters above the input patches, elements
// below them (hierarchy.h).
#include "radiosity/hierarchy.h"

#include "core/hash.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <numeric>

namespace lambert::radiosity::hr {

Element &Element::operator=(const Element &o) {
    corners = o.corners;
    corner_count = o.corner_count;
    depth = o.depth;
    patch = o.patch;
    parent = o.parent;
    first_child.store(o.first_child.load());
    key = o.key;
    centroid = o.centroid;
    normal = o.normal;
    area = o.area;
    radius = o.radius;
    B = o.B;
    H = o.H;
    links = o.links;
    return *this;
}

Point3 polygon_centroid(std::span<const Point3> polygon) {
    // Fan from the first corner: each triangle's centroid weighted by its area.
    Point3 sum(0.0);
    double total = 0;
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
        const double a = glm::length(glm::cross(polygon[k] - polygon[0], polygon[k + 1] - polygon[0]));
        sum += a * (polygon[0] + polygon[k] + polygon[k + 1]) / 3.0;
        total += a;
    }
    if (total <= 0) {
        for (const Point3 &p : polygon) sum += p;
        return sum / double(polygon.size());
    }
    return sum / total;
}

namespace {
double bounding_radius(std::span<const Point3> polygon, const Point3 &c) {
    double r = 0;
    for (const Point3 &p : polygon) r = std::max(r, glm::length(p - c));
    return r;
}

AxisSums axis_sums(const Normal3 &n, double weight) {
    return {weight * std::max(0.0, n.x), weight * std::max(0.0, -n.x), weight * std::max(0.0, n.y),
            weight * std::max(0.0, -n.y), weight * std::max(0.0, n.z), weight * std::max(0.0, -n.z)};
}

/// The smallest cone (axis, half-angle) that holds two cones, up to a half-angle of π.
std::pair<Normal3, double> merge_cones(const Normal3 &a, double alpha, const Normal3 &b, double beta) {
    const double theta = std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0));
    if (theta + beta <= alpha) return {a, alpha};
    if (theta + alpha <= beta) return {b, beta};
    const double gamma = 0.5 * (theta + alpha + beta);
    if (gamma >= kPi || theta >= kPi - 1e-9) return {a, kPi};
    // Turn a toward b by gamma − alpha, in their plane (slerp); pad the angle by the rounding.
    const double t = (gamma - alpha) / theta, s = std::sin(theta);
    const Normal3 axis = glm::normalize((std::sin((1 - t) * theta) / s) * a + (std::sin(t * theta) / s) * b);
    return {axis, std::min(kPi, gamma + 1e-9)};
}

void fill_element(Element &e) {
    e.area = glm::length(vector_area(e.polygon()));
    e.centroid = polygon_centroid(e.polygon());
    e.radius = bounding_radius(e.polygon(), e.centroid);
}
}  // namespace

Hierarchy::Hierarchy(const PatchMesh &m, double min_area_) : mesh(m), min_area(min_area_) {
    const std::uint32_t n = mesh.radiating_patches;
    rho.resize(n);
    E.resize(n);
    elements.grow_by(n);
    std::array<Point3, 4> storage;
    for (std::uint32_t p = 0; p < n; ++p) {
        const Patch &patch = mesh.patches[p];
        const Material &material = mesh.surfaces[patch.surface].material;
        rho[p] = material.rho;
        E[p] = material.E;
        Element &e = elements[p];
        const auto corners = mesh.corners(p, storage);
        e.corner_count = static_cast<std::uint8_t>(corners.size());
        std::copy(corners.begin(), corners.end(), e.corners.begin());
        e.patch = p;
        e.key = hash(0xE1E1u, p);
        e.normal = patch.normal;
        e.area = patch.area;
        e.centroid = patch.centroid;
        e.radius = bounding_radius(e.polygon(), e.centroid);
        e.B = material.E;
    }
    order.resize(n);
    std::iota(order.begin(), order.end(), 0u);
    leaf_cluster.assign(n, kNone);
    if (n == 1) {
        root = NodeRef::element(0);
    } else if (n > 1) {
        clusters.reserve(n - 1);
        build(0, n, kNone);
        root = NodeRef::cluster(0);
    }
    set_exposure(std::vector<double>(n, 1.0));
    ordered_area_normal.resize(n);
    ordered_B.resize(n);
    for (std::uint32_t k = 0; k < n; ++k) ordered_area_normal[k] = elements[order[k]].area * elements[order[k]].normal;
    update_cluster_power();
}

std::uint32_t Hierarchy::build(std::uint32_t begin, std::uint32_t end, std::uint32_t parent) {
    // A binary tree of the patches order[begin, end), split at the median centroid along the
    // longest axis of the centroids' box; ties broken by patch id, so the tree is the same on
    // every run. Children are a cluster, or an input patch's root element where one patch is left.
    const auto index = static_cast<std::uint32_t>(clusters.size());
    clusters.emplace_back();
    {
        Cluster &c = clusters[index];
        c.begin = begin, c.end = end, c.parent = parent;
        c.key = hash(0xC1C1u, index);
    }
    Point3 clo(1e300), chi(-1e300);
    for (std::uint32_t k = begin; k < end; ++k) {
        const Point3 &x = elements[order[k]].centroid;
        clo = glm::min(clo, x), chi = glm::max(chi, x);
    }
    const Vector3 extent = chi - clo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, [&](std::uint32_t a, std::uint32_t b) {
        const double xa = elements[a].centroid[axis], xb = elements[b].centroid[axis];
        return xa < xb || (xa == xb && a < b);
    });
    std::array<NodeRef, 2> children;
    const std::array<std::pair<std::uint32_t, std::uint32_t>, 2> halves = {{{begin, mid}, {mid, end}}};
    for (int h = 0; h < 2; ++h) {
        const auto [b, e] = halves[h];
        if (e - b == 1) {
            children[h] = NodeRef::element(order[b]);
            leaf_cluster[order[b]] = index;
        } else {
            children[h] = NodeRef::cluster(build(b, e, index));
        }
    }
    // Geometry from the children (their patches' corners bound it).
    Cluster &c = clusters[index];
    c.children = children;
    // The normal cone: the children's merged (an element's is its normal), and Σ A n.
    auto cone_of = [&](NodeRef child) -> std::pair<Normal3, double> {
        if (!child.is_cluster()) return {elements[child.index()].normal, 0.0};
        const Cluster &cc = clusters[child.index()];
        return {cc.axis, cc.cone_sin > 1 ? kPi : std::asin(cc.cone_sin)};
    };
    const auto [axis0, angle0] = cone_of(children[0]);
    const auto [axis1, angle1] = cone_of(children[1]);
    const auto [cone_axis, cone_angle] = merge_cones(axis0, angle0, axis1, angle1);
    c.axis = cone_axis;
    c.cone_sin = cone_angle > 0.5 * kPi ? 2.0 : std::sin(cone_angle);
    double area = 0;
    Point3 weighted(0.0), lo(1e300), hi(-1e300);
    c.planar = true;
    c.normal = elements[order[begin]].normal;
    for (std::uint32_t k = begin; k < end; ++k) {
        const Element &e = elements[order[k]];
        area += e.area;
        weighted += e.area * e.centroid;
        for (const Point3 &p : e.polygon()) lo = glm::min(lo, p), hi = glm::max(hi, p);
        c.area_moment += e.area * e.normal;
        const AxisSums s = axis_sums(e.normal, e.area);
        for (int a = 0; a < 6; ++a) c.area_sums[a] += s[a];
        c.rho_max = std::max(c.rho_max, max_component(rho[e.patch]));
        if (glm::dot(e.normal, c.normal) < 1 - 1e-12) c.planar = false;
    }
    c.area = area;
    c.centre = area > 0 ? weighted / area : 0.5 * (lo + hi);
    c.lo = lo, c.hi = hi;
    double r = 0;
    for (std::uint32_t k = begin; k < end; ++k)
        for (const Point3 &p : elements[order[k]].polygon()) r = std::max(r, glm::length(p - c.centre));
    c.radius = r;
    return index;
}

std::uint32_t Hierarchy::children(std::uint32_t index) {
    Element &e = elements[index];
    const std::uint32_t existing = e.first_child.load(std::memory_order_acquire);
    if (existing != kNone) return existing;
    if (!can_split(e)) return kNone;
    std::lock_guard lock(split_mutex_[e.key % split_mutex_.size()]);
    if (const std::uint32_t again = e.first_child.load(std::memory_order_acquire); again != kNone) return again;
    const auto &c = e.corners;
    std::array<std::array<Point3, 4>, 4> parts;
    std::uint8_t count;
    if (e.corner_count == 4) {
        const Point3 m01 = 0.5 * (c[0] + c[1]), m12 = 0.5 * (c[1] + c[2]), m23 = 0.5 * (c[2] + c[3]), m30 = 0.5 * (c[3] + c[0]);
        const Point3 mid = 0.25 * ((c[0] + c[1]) + (c[2] + c[3]));
        parts = {{{c[0], m01, mid, m30}, {m01, c[1], m12, mid}, {mid, m12, c[2], m23}, {m30, mid, m23, c[3]}}};
        count = 4;
    } else {
        const Point3 m01 = 0.5 * (c[0] + c[1]), m12 = 0.5 * (c[1] + c[2]), m20 = 0.5 * (c[2] + c[0]);
        parts = {{{c[0], m01, m20, m20}, {m01, c[1], m12, m12}, {m20, m12, c[2], c[2]}, {m01, m12, m20, m20}}};
        count = 3;
    }
    const auto first = static_cast<std::uint32_t>(elements.grow_by(4) - elements.begin());
    const Element &parent = elements[index];  // grow_by keeps references valid
    for (std::uint32_t k = 0; k < 4; ++k) {
        Element &child = elements[first + k];
        child.corners = parts[k];
        child.corner_count = count;
        child.depth = static_cast<std::uint8_t>(parent.depth + 1);
        child.patch = parent.patch;
        child.parent = index;
        child.key = hash(parent.key, k);
        child.normal = parent.normal;
        child.B = parent.B;
        fill_element(child);
    }
    elements[index].first_child.store(first, std::memory_order_release);
    return first;
}

Hierarchy::SurfacePoint Hierarchy::sample(NodeRef n, double u, double v, double w) const {
    const Element *e;
    if (n.is_cluster()) {
        // A patch by area: the prefix sums over the cluster's range.
        // A patch by exposed area (a cluster wholly inside solids: by index).
        const Cluster &c = clusters[n.index()];
        std::uint32_t k;
        if (area_prefix[c.end] > area_prefix[c.begin]) {
            const double target = area_prefix[c.begin] + w * (area_prefix[c.end] - area_prefix[c.begin]);
            auto it = std::upper_bound(area_prefix.begin() + c.begin + 1, area_prefix.begin() + c.end + 1, target);
            k = std::min<std::uint32_t>(static_cast<std::uint32_t>(it - area_prefix.begin()) - 1, c.end - 1);
        } else {
            k = std::min<std::uint32_t>(c.begin + static_cast<std::uint32_t>(w * (c.end - c.begin)), c.end - 1);
        }
        e = &elements[order[k]];
    } else {
        e = &elements[n.index()];
    }
    // Uniform on the polygon: a triangle of its fan by area, then uniform in that triangle.
    const auto &c = e->corners;
    Point3 a = c[0], b = c[1], d = c[2];
    if (e->corner_count == 4) {
        const double a1 = glm::length(glm::cross(c[1] - c[0], c[2] - c[0])), a2 = glm::length(glm::cross(c[2] - c[0], c[3] - c[0]));
        const double split = a1 / (a1 + a2);
        if (u < split) {
            u = u / split;
        } else {
            u = (u - split) / (1 - split);
            b = c[2], d = c[3];
        }
    }
    const double su = std::sqrt(u);
    return {(1 - su) * a + su * (1 - v) * b + su * v * d, e->normal, e->patch};
}

RGB Hierarchy::intensity(NodeRef n, const Vector3 &d, bool unit) const {
    if (!n.is_cluster()) {
        const Element &e = elements[n.index()];
        const double projected = std::max(0.0, glm::dot(e.normal, d)) * e.area;
        return unit ? RGB(projected) : projected * e.B;
    }
    const Cluster &c = clusters[n.index()];
    if (c.planar) {
        const double cosine = std::max(0.0, glm::dot(c.normal, d));
        return unit ? RGB(cosine * c.area) : cosine * c.power;
    }
    switch (facing(c, d)) {
    case Facing::back: return RGB(0.0);
    case Facing::front:
        if (unit) return RGB(std::max(0.0, glm::dot(c.area_moment, d)));
        return glm::max(RGB(glm::dot(c.moment[0], d), glm::dot(c.moment[1], d), glm::dot(c.moment[2], d)), RGB(0.0));
    case Facing::both: break;
    }
    // d's plane cuts the cone: a small cluster in one pass over its patches, a large one by its
    // two halves (the cones below are narrower).
    constexpr std::uint32_t kLoop = 128;
    if (c.end - c.begin <= kLoop) {
        RGB sum(0.0);
        for (std::uint32_t k = c.begin; k < c.end; ++k) {
            const double projected = glm::dot(ordered_area_normal[k], d);
            if (projected > 0) sum += unit ? RGB(projected) : projected * ordered_B[k];
        }
        return sum;
    }
    return intensity(c.children[0], d, unit) + intensity(c.children[1], d, unit);
}

void Hierarchy::set_exposure(std::vector<double> e) {
    exposure = std::move(e);
    area_prefix.assign(order.size() + 1, 0.0);
    for (std::size_t k = 0; k < order.size(); ++k) area_prefix[k + 1] = area_prefix[k] + elements[order[k]].area * exposure[order[k]];
}

void Hierarchy::update_cluster_power() {
    for (std::size_t k = 0; k < order.size(); ++k) ordered_B[k] = elements[order[k]].B;
    // Children come after their parent in `clusters`, so a reverse sweep sees them first.
    for (std::size_t k = clusters.size(); k-- > 0;) {
        Cluster &c = clusters[k];
        c.power = RGB(0.0);
        c.power_sums = {};
        c.moment = {};
        for (const NodeRef child : c.children) {
            if (child.is_cluster()) {
                const Cluster &cc = clusters[child.index()];
                c.power += cc.power;
                for (int a = 0; a < 6; ++a) c.power_sums[a] += cc.power_sums[a];
                for (int ch = 0; ch < 3; ++ch) c.moment[ch] += cc.moment[ch];
            } else {
                const Element &e = elements[child.index()];
                c.power += e.area * e.B;
                for (int ch = 0; ch < 3; ++ch) c.moment[ch] += (e.area * e.B[ch]) * e.normal;
                const AxisSums s = axis_sums(e.normal, e.area * max_component(e.B));
                for (int a = 0; a < 6; ++a) c.power_sums[a] += s[a];
            }
        }
    }
}

std::size_t Hierarchy::bytes() const {
    std::size_t total = elements.size() * sizeof(Element) + clusters.size() * sizeof(Cluster);
    total += order.size() * 8 + area_prefix.size() * 8 + exposure.size() * 8 + rho.size() * 2 * sizeof(RGB);
    total += ordered_area_normal.size() * sizeof(Vector3) + ordered_B.size() * sizeof(RGB);
    for (const Element &e : elements) total += e.links.capacity() * sizeof(Link);
    for (const Cluster &c : clusters) total += c.links.capacity() * sizeof(Link) + c.flux.capacity() * sizeof(RGB);
    return total;
}

}  // namespace lambert::radiosity::hr
