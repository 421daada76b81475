// Internal to the hierarchical solver (hierarchical.cpp): the two hierarchies and the links.
//
// Above the input: clusters, a binary bounding-volume hierarchy over the input patches (median
// split of the centroids along the longest axis), whose patches are contiguous in `order`.
// Below it: elements, each input patch a root that splits on demand into four (a quad at its
// edges' midpoints and its centre, a triangle at its edges' midpoints), down to a minimum area.
// Elements are made while links are refined, from many threads; they live in a
// tbb::concurrent_vector, so that references stay valid while it grows, and their storage
// index depends on the thread schedule. Nothing computed depends on it: every random number
// is seeded by the element's key (its input patch and its path of child indices), and results
// are read in tree order.
#pragma once

#include "core/math.h"
#include "meshing/patch_mesh.h"

#include <tbb/concurrent_vector.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

namespace lambert::radiosity::hr {

inline constexpr std::uint32_t kNone = 0xFFFFFFFFu;

/// A node of either hierarchy: the top bit says which (set: a cluster), the rest is its index.
struct NodeRef {
    std::uint32_t bits = kNone;
    static NodeRef cluster(std::uint32_t i) { return {i | 0x80000000u}; }
    static NodeRef element(std::uint32_t i) { return {i}; }
    bool is_cluster() const { return (bits & 0x80000000u) != 0; }
    std::uint32_t index() const { return bits & 0x7FFFFFFFu; }
    bool operator==(const NodeRef &) const = default;
};

/// How a link carries light, by what its ends are. Elements are planar: one cosine for the
/// whole receiver, and the source's exitance B. A cluster source sends its radiant intensity
/// toward the receiver, I(d) = Σ_l A_l B_l cos⁺(n_l, d) (times 1/π, folded into the factor),
/// summed over its patches every iteration; a cluster receiver hands what arrives to each of its
/// patches by that patch's own cosine (α-transport: Smits, Arvo & Greenberg 1994).
enum class LinkKind : std::uint8_t {
    element_element,  // H_R += factor · B_S; factor = F_RS, the form factor (with visibility)
    element_cluster,  // H_R += factor · I_S(−d); factor = V cos_R / (π r²)
    cluster_element,  // Φ = factor · B_S, then H_k += Φ cos⁺(n_k, d) for each patch k of R; factor = V A_S cos_S / (π r²)
    cluster_cluster,  // Φ = factor · I_S(−d), handed down the same way; factor = V / (π r²)
};

/// How the visibility of a link was decided.
enum class Sight : std::uint8_t {
    full,     // no shadow ray blocked
    partial,  // some blocked: the factor holds the visible fraction
    none,     // every one blocked: factor 0, kept so that it is refined when its bound grows
};

/// One link, stored with its receiver: light from `source` arrives at the receiver.
struct Link {
    NodeRef source;
    LinkKind kind = LinkKind::element_element;
    Sight sight = Sight::full;
    bool pending = false;  // a candidate, made by refining a parent's link, not yet evaluated
    float factor = 0;
    // Element–element: the oracle's error of the link is error_factor × the source's largest
    // exitance B. With a cluster end, partly visible, to a receiver that cannot split: the
    // visible fraction's standard error, which scales the bound (0 otherwise; links.h).
    float error_factor = 0;
    std::array<float, 3> direction{};  // receiver → source, unit (links with a cluster end)
};

/// Per-node bounds for the oracle, over the patches below it: Σ A max(0, ±n_x), ±n_y, ±n_z
/// (projected area toward any direction d is at most Σ_axes |d_a| · the sum for d_a's sign).
using AxisSums = std::array<double, 6>;

struct Element {
    std::array<Point3, 4> corners{};
    std::uint8_t corner_count = 0;
    std::uint8_t depth = 0;  // 0: the input patch itself
    std::uint32_t patch = 0;  // its input patch
    std::uint32_t parent = kNone;
    std::atomic<std::uint32_t> first_child{kNone};  // four children at [first_child, first_child + 4)
    std::uint64_t key = 0;
    Point3 centroid{0.0};
    Normal3 normal{0.0};
    double area = 0, radius = 0;  // radius: of the sphere about the centroid that holds it
    RGB B{0.0};       // exitance (the area average of its leaves')
    RGB H{0.0};       // irradiance gathered through its own links in the last sweep
    std::vector<Link> links;

    Element() = default;
    Element(const Element &o) { *this = o; }
    Element &operator=(const Element &o);
    std::span<const Point3> polygon() const { return {corners.data(), corner_count}; }
    bool has_children() const { return first_child.load(std::memory_order_acquire) != kNone; }
};

struct Cluster {
    std::uint32_t begin = 0, end = 0;  // its patches: order[begin, end)
    std::uint32_t parent = kNone;
    std::array<NodeRef, 2> children{};  // a cluster or an input patch's root element each
    std::uint64_t key = 0;
    Point3 centre{0.0};  // area centroid of its patches
    double radius = 0;   // of the sphere about centre that holds them
    double area = 0;
    double rho_max = 0;  // largest reflectance of any channel of any patch in it
    Point3 lo{0.0}, hi{0.0};  // bounding box
    AxisSums area_sums{};     // Σ A max(0, ±n_axis)
    AxisSums power_sums{};    // Σ A max_c(B_c) max(0, ±n_axis), after the last sweep
    // Where every patch in it has the same normal (a wall's patches), that normal, so that its
    // intensity is cos⁺(n, d) Σ A B and a cosine handed down is the same for all (planar = true).
    bool planar = false;
    Normal3 normal{0.0};
    // A cone about `axis` that holds every patch normal, by the sine of its half-angle (> 1 for
    // a half-angle beyond 90°): where all normals face a direction d (or all face away),
    // Σ A B cos⁺(n, d) is the moment Σ A B n times d (or 0), whatever the cluster's size.
    Normal3 axis{0.0};
    double cone_sin = 0;
    Vector3 area_moment{0.0};               // Σ A n
    std::array<Vector3, 3> moment{};        // per channel Σ A B n, after the last sweep
    RGB power{0.0};  // Σ A B over its patches, after the last sweep
    std::vector<Link> links;
    std::vector<RGB> flux;  // per link, Φ of the last sweep (cluster receivers hand it down)
};

/// Where a cluster's normals lie against a direction d: all with n · d ≥ 0, all ≤ 0, or both.
enum class Facing { front, back, both };
inline Facing facing(const Cluster &c, const Vector3 &d) {
    constexpr double kMargin = 1e-12;  // floating-point slack: a cosine of −1e-12 counted as 0 errs by that
    const double cosine = glm::dot(c.axis, d);
    if (cosine >= c.cone_sin + kMargin) return Facing::front;
    if (cosine <= -c.cone_sin - kMargin) return Facing::back;
    return Facing::both;
}

/// Both hierarchies over one patch mesh's radiating patches.
class Hierarchy {
  public:
    Hierarchy(const PatchMesh &mesh, double min_area);

    const PatchMesh &mesh;
    double min_area;
    std::vector<std::uint32_t> order;        // input patches in cluster order
    std::vector<double> area_prefix;         // Σ of exposed areas A · exposure of order[0, k), for sampling a cluster's patches
    // Per input patch, the share of it not inside a solid (set_exposure; 1 until then): what a
    // cluster hands down reaches only that share, and clusters are sampled by it.
    std::vector<double> exposure;
    std::vector<std::uint32_t> leaf_cluster;  // per input patch: the cluster whose child it is
    std::vector<Cluster> clusters;            // clusters[0] is the root (if there are two patches or more)
    tbb::concurrent_vector<Element> elements;  // elements[p] is input patch p's root, for p < #R
    std::vector<RGB> rho, E;                   // per input patch (its surface's material)
    // Per input patch in cluster order (order[k]): A n, and B after the last sweep, so that a
    // small cluster's intensity is one pass over contiguous memory.
    std::vector<Vector3> ordered_area_normal;
    std::vector<RGB> ordered_B;
    NodeRef root;                              // a cluster, or the only element

    std::uint32_t patch_count() const { return static_cast<std::uint32_t>(rho.size()); }
    /// The four children of element e, made on first call (thread-safe); kNone where e cannot
    /// be split (its area is below min_area × 4).
    std::uint32_t children(std::uint32_t e);
    bool can_split(const Element &e) const { return e.area >= 4 * min_area; }

    // Node properties, for either kind.
    Point3 centre(NodeRef n) const { return n.is_cluster() ? clusters[n.index()].centre : elements[n.index()].centroid; }
    double radius(NodeRef n) const { return n.is_cluster() ? clusters[n.index()].radius : elements[n.index()].radius; }
    double area(NodeRef n) const { return n.is_cluster() ? clusters[n.index()].area : elements[n.index()].area; }
    std::uint64_t key(NodeRef n) const { return n.is_cluster() ? clusters[n.index()].key : elements[n.index()].key; }
    /// A point on the node's patches, uniform in area (u, v, w uniform in [0, 1)), and the
    /// input patch it lies on and that patch's normal.
    struct SurfacePoint {
        Point3 p;
        Normal3 n;
        std::uint32_t patch;
    };
    SurfacePoint sample(NodeRef n, double u, double v, double w) const;

    /// Input patch p's radiosity: its root element's B.
    const RGB &patch_B(std::uint32_t p) const { return elements[p].B; }
    /// Σ A B cos⁺(n, d) over a node's patches (for an element, its own area, B and normal); with
    /// `unit`, B = 1. Exact: the normal cones (Cluster::axis) reduce it to the moments of the
    /// subclusters that lie wholly on one side, so only those that d's plane cuts are opened.
    RGB intensity(NodeRef n, const Vector3 &d, bool unit = false) const;
    /// Sets each input patch's exposure and samples clusters by exposed area from then on.
    void set_exposure(std::vector<double> exposure);
    /// Recomputes every cluster's power, power_sums, moment (bottom-up) from the patches' B.
    void update_cluster_power();

    /// Bytes held by the hierarchies and their links (an estimate from the containers' sizes).
    std::size_t bytes() const;

  private:
    std::uint32_t build(std::uint32_t begin, std::uint32_t end, std::uint32_t parent);
    std::array<std::mutex, 64> split_mutex_;
};

/// Area centroid of a planar polygon.
Point3 polygon_centroid(std::span<const Point3> polygon);

}  // namespace lambert::radiosity::hr
