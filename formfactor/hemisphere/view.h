// Internal to formfactor/: exact hidden-surface removal from a point, for the `hemisphere`
// estimator (hemisphere/row.h).
//
// From a point x on patch i, every polygon in front of i's plane is projected centrally onto
// the plane at unit height above x: the open hemisphere maps onto the whole plane, and a
// direction (u, v, 1) meets the polygon whose projection covers (u, v) nearest along it. The
// projections go into a visibility tree (hemisphere/bsp.h) whose leaves are labelled with the
// nearest polygon. The form factor from x to the part of A_j that x sees is then the contour
// integral over the leaves labelled j; they tile what x sees, so in a closed enclosure the
// factors of one point sum to 1 up to rounding. The back faces of closed shells
// (PatchGeometry::shell) are left out from points on the side their normals face.
//
// Patches that cannot block (PatchGeometry::blocks: those on the scene's convex hull, a room's
// walls) are not inserted. Nothing lies behind them, so no two of them overlap as seen from a
// point of the scene, and only patches that can block hide them: after those are in the tree,
// each of them goes down it, and its fragments that reach empty leaves are its factor, summed
// at once. The tree holds the blockers alone and is not cut further by the wall patches.
//
// Blockers that PatchGeometry joins into faces (a box's side meshed into a grid: coplanar, one
// convex polygon together) go in as their face's polygon, so that the tree is cut along the
// faces' edges, not the grid's; a convex solid (PatchGeometry::solid_corners: a box) seen from
// outside goes in as its outline, the convex hull of its corners' projections, whose depth is
// the farthest of its front planes' (where a ray enters a convex solid). Each patch of a face,
// and each patch of a solid that x sees the front of, is then cut down to the leaves that hold
// its face or solid (or taken whole where no fragment of them was hidden): what x sees of it.
#pragma once

#include "formfactor/hemisphere/bsp.h"
#include "formfactor/patch_geometry.h"

#include <array>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace lambert::formfactor::hemisphere {

class View {
  public:
    /// The scene as seen from the front of patch i: every patch but i, clipped to the half-space
    /// kLift of the scene's size above i's plane (so that projections stay finite; the band cut
    /// off is seen at elevations of order 1e-9 and weighs their square).
    /// With `include`, only the patches k with (*include)[k]: the factors of the patches it
    /// holds are then exact for those whose every blocker it holds too. Closed shells' back faces
    /// are then not left out (which side of a shell x is on is found from the shell's faces, and
    /// some may be missing); what hides them is in the view, so this only costs time.
    ///
    /// With a `lumped` range of patches [first, second), none of which can block: they are left
    /// out, and view() gives them together, at patch `first`, as what x sees of nothing else
    /// (1 − Σ over the leaves that hold anything). That is their factor where nothing but them
    /// lies beyond the view's blockers (an enclosure around them: enclosure_surface), and the
    /// view holds every blocker (no `include`).
    View(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const std::vector<std::uint8_t> *include = nullptr,
         std::pair<std::uint32_t, std::uint32_t> lumped = {0, 0});

    /// f_j(x) = F(x → the part of A_j that x sees) for every radiating patch j that x sees the
    /// front of, increasing j, into `out` (replaced). x lies on patch i. With `wanted`, only for
    /// the j with (*wanted)[j] (the others still hide what they hide, and cost less: most are
    /// not sent down the tree).
    void view(const Point3 &x, std::vector<std::pair<std::uint32_t, double>> &out, const std::vector<std::uint8_t> *wanted = nullptr);

    /// How many patches the view holds.
    std::size_t size() const { return patches_; }

    /// After view(x): the patch that x sees in world direction d (−1: none, or d not in front of
    /// i's plane). For tests against ray casting.
    int seen(const Vector3 &d) const;
    /// After view(x): the visibility tree, for tests of its invariants.
    const VisibilityBsp &tree() const { return tree_; }

  private:
    enum class Where { inside, outside, across };
    /// Where the convex polygon p lies against a leaf's convex cell, clear of every edge's line
    /// by more than the line's precision: wholly inside, wholly outside one edge, or neither.
    static Where place(const Polygon2 &p, std::span<const Point2> cell);
    std::vector<int> nearest_solids(const PatchGeometry &g, std::uint32_t i, const std::vector<std::uint8_t> *include) const;
    bool hidden_from_row(const PatchGeometry &g, std::uint32_t i, std::uint32_t k, std::span<const int> hiders) const;
    // A face of PatchGeometry::kMaxFaceCorners clipped once; a solid of kMaxSolidCorners, and
    // its outline from a point.
    static constexpr int kSourceCorners = 12;
    static_assert(kSourceCorners >= int(PatchGeometry::kMaxFaceCorners) + 1 && kSourceCorners >= int(PatchGeometry::kMaxSolidCorners));
    struct Source {  // a polygon clipped to the half-space above i's plane, in i's frame
        /// A patch; a solid's corners, its outline projected from each point, its patches in
        /// members_; or a face's polygon (PatchGeometry::face), its patches in members_. The
        /// order is the sort's among sources at one distance.
        enum class Kind : std::uint8_t { patch, solid, face };
        Kind kind = Kind::patch;
        std::uint32_t patch = 0;  // Kind::patch: the patch
        /// A solid or a face: a source that stands for a group of patches.
        bool group() const { return kind != Kind::patch; }
        int count;
        std::array<Point3, kSourceCorners> q;  // (t, b, height) relative to i's centroid
        Vector3 n;                // plane n · q = d
        double d;
        double order;             // insertion order: distance from i's centroid
        double low, high;         // its corners' least and greatest height
        int shell;                // PatchGeometry::shell of its patch (a solid: −1)
        int face = -1;            // a face's polygon: PatchGeometry's index of it
        int solid = -1;           // a solid: its index in solids_
    };
    struct LocalPlane {  // a solid's plane in i's frame: n · q = d
        Vector3 n{0.0};
        double d = 0;
    };
    struct Solid {  // a convex solid (PatchGeometry::solid_corners) that can go in as its outline
        int planes, plane_count;  // its planes in solid_planes_
        int source = -1;          // in sources_
    };
    /// The depth oracle of the tree (VisibilityBsp): heights over the projection plane.
    struct Depth {
        const View &view;
        double depth(int source, const Point2 &p) const { return view.depth(source, p); }
        double lowest(int source, const Polygon2 &p, const Box &box) const { return view.lowest(source, p, box); }
    };

    // The constructor's steps.
    Point3 to_local(const Point3 &p) const;
    /// The part of a polygon (plane normal nk) above the lift, in i's frame; false if none.
    bool clip_above(std::span<const Point3> polygon, const Normal3 &nk, Source &s) const;
    void add_faces(const PatchGeometry &g, const std::vector<std::uint8_t> &face_in);
    void add_solids(const PatchGeometry &g, std::vector<std::vector<Source>> &solid_members, std::vector<std::vector<Source>> &solid_parts);
    void sort_sources(const std::vector<std::vector<Source>> &face_members, const std::vector<std::vector<Source>> &solid_parts);
    void find_member_edges(const PatchGeometry &g);
    void prepare_shells(const PatchGeometry &g, std::uint32_t i);

    // view()'s steps.
    void outline_solids();
    void insert_blockers();
    template <class Want> void add_hulls(Want &&want);
    template <class Want> void sum_leaves(Want &&want);
    template <class Want> void add_members(Want &&want);
    /// One member of a face or solid seen in part: its projection cut down to each leaf that holds the group.
    void add_member_parts(int member, const Polygon2 &projected, std::span<const std::pair<int, int>> leaves);
    void add(std::uint32_t patch, double f) {
        if (!counted_[patch]) counted_[patch] = 1, touched_.push_back(patch);  // (a sum can be 0 after a leaf: a mark)
        sum_[patch] += f;
    }

    /// The source's central projection, counter-clockwise, its edges tagged 0, 1, …; false if
    /// it is seen edge-on. A solid's: the convex hull of its corners' projections.
    bool project(const Source &source, Polygon2 &out) const;
    void find_hidden_shells();
    double depth(int source, const Point2 &p) const;
    /// A lower bound on the source's height over a fragment whose bounding box is `box`.
    double lowest(int source, const Polygon2 &p, const Box &box) const;
    /// A point q (i's frame, above the lift) projected from this view's x onto the plane at unit height.
    Point2 projection(const Point3 &q) const { return Point2(q.x - x_.x, q.y - x_.y) / q.z; }
    /// d − n · x for x (per view): below 0 where x sees the source's front.
    double e_of(const Vector3 &n, double d) const { return d - (n.x * x_.x + n.y * x_.y); }
    double e_of(const Source &s) const { return e_of(s.n, s.d); }
    /// Whether the shell (−1: none) is a solid that goes in as its outline from this view's x.
    bool in_outline(int shell) const { return shell >= 0 && solid_of_shell_[shell] >= 0 && outline_[solid_of_shell_[shell]]; }

    const PatchMesh &mesh_;
    double lift_ = 0;  // the clip height above i's plane
    Point3 origin_{0.0};
    Vector3 t_{0.0}, b_{0.0}, n_{0.0};
    std::vector<Source> sources_;
    std::vector<Source> members_;                 // the patches of the faces and solids among sources_, by source
    std::vector<std::pair<int, int>> members_of_;  // per source: its members_ [first, first + count)
    // Per member, per edge: whether it can cut a leaf of its face or solid, which holds the
    // member's projection on the side of each edge that lies on the face's boundary or the
    // solid's outline: kCuts (inside), kBoundary (on the face's boundary), or the solid's other
    // plane through it (in solid_planes_: on the outline where x does not see its front).
    static constexpr int kCuts = -1, kBoundary = -2;
    std::vector<std::array<int, kSourceCorners>> member_edges_;
    std::vector<std::uint8_t> plane_front_;       // per solid plane, per view: x sees its front (front_)
    std::size_t patches_ = 0;                     // how many patches the view holds
    std::pair<std::uint32_t, std::uint32_t> lumped_{0, 0};  // patches left out, given together at the first
    std::vector<int> sequence_;           // insertion order of the sources that can block
    std::vector<int> hull_;               // the sources that cannot block (PatchGeometry::blocks)
    std::vector<std::uint8_t> visible_;   // per source: seen by the last view
    std::vector<std::uint8_t> outward_;   // per shell: PatchGeometry::shell_outward
    std::vector<std::uint8_t> apart_;     // per shell: its box and patch i's are apart
    std::vector<std::uint8_t> decided_;   // per shell: apart, and which side of it i is on is known
    std::vector<std::uint8_t> settled_, unsure_;  // find_hidden_shells' scratch, per shell
    std::vector<double> nearest_;
    std::vector<int> facing_;
    std::vector<Solid> solids_;
    std::vector<LocalPlane> solid_planes_;
    std::vector<int> solid_of_shell_;  // per shell: its index in solids_, −1 none
    // Per view:
    bool cull_shells_ = true;           // whether back faces of closed shells may be left out
    std::vector<std::uint8_t> cull_;    // per shell: x is on the side its normals face (its back faces are hidden)
    Point2 x_{0.0};                     // x in i's frame
    std::vector<double> e_;             // per source: d − n · x (< 0: x sees its front; a solid: −1 where outline_)
    std::vector<std::uint8_t> outline_;  // per solid: x lies outside it, and it goes in as its outline
    std::vector<std::pair<Vector3, double>> front_;  // the planes of the solids that x sees the front of: n, e = d − n · x
    std::vector<std::pair<int, int>> front_of_;      // per solid: its planes in front_ [first, first + count)
    std::vector<std::pair<int, int>> grouped_;  // the leaves that hold faces or solids: (label, leaf), by label
    std::vector<std::array<Line, kSourceCorners>> lines_;  // per source: its projected edges' lines (inside > 0)
    VisibilityBsp tree_;
    std::vector<double> sum_;
    std::vector<std::uint8_t> counted_;  // per radiating patch: in touched_
    std::vector<std::uint32_t> touched_;
};

}  // namespace lambert::formfactor::hemisphere
