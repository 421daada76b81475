// Internal to formfactor/hemisphere/: the visibility tree of one view, a 2D BSP over the
// projection plane (as in Chin & Feiner's shadow-volume BSP trees, 1989) whose leaves are
// labelled with the nearest source polygon so far (−1: nothing).
//
// Sources are inserted nearest first. A fragment of a source's projection goes down the tree,
// cut by the lines it straddles, and at each leaf it reaches it replaces the leaf's label where
// it is nearer: sources do not cross, so one of the two is nearer over the whole fragment, and
// one depth comparison at the fragment's centre decides. The leaf is then replaced by a chain of
// the source's edge lines that bound the fragment: outside each, the old label on its cell cut
// down; inside them all, the source over exactly the fragment.
//
// The depth oracle is passed in (a template parameter, so that its calls inline): for a label
// and a direction (u, v) on the projection plane, depth(label, p) is the height above the
// emitter's plane at which the ray towards (u, v, 1) meets the label's polygon, and
// lowest(label, fragment, box) a lower bound on that height over a fragment whose bounding
// box is `box`. Sources must not cross: the tree does not check it.
//
// Invariants (check() verifies them; the tests call it):
// - every inner node has two children whose parent it is, and a unit-normal line;
// - a labelled leaf holds a convex cell of at least three corners, counter-clockwise, in cells();
// - Node::top is the greatest height that any leaf below holds (∞ where one holds nothing),
//   and extent() the bounding box of the labelled cells below.
#pragma once

#include "core/check.h"
#include "formfactor/hemisphere/polygon2.h"
#include "formfactor/hemisphere/tolerances.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace lambert::formfactor::hemisphere {

class VisibilityBsp {
  public:
    struct alignas(64) Node {  // one cache line: a descent touches one line per node
        Line line;
        int front = -1, back = -1;  // inner node: children; leaf: front = -1
        int label = -1;             // leaf: source index, −1 nothing
        std::uint32_t first = 0, count = 0;  // labelled leaf: its cell in cells()
        int parent = -1;
        // The greatest height above the emitter's plane of what the subtree's leaves hold (∞ if
        // one holds nothing): a fragment whose every point is higher is hidden everywhere below.
        double top = std::numeric_limits<double>::infinity();
        bool leaf() const { return front < 0; }
    };
    /// What a fragment's descent needs of it, until it is cut.
    struct Shape {
        Box box;
        double eps;  // tolerance(p)
        double low;  // a lower bound on its height (∞: not asked)
    };
    /// descend_hull's leaf for a fragment that no labelled leaf below the node it reached overlaps.
    static constexpr int kWhole = -2;

    /// `labels`: how many sources may be inserted (their indices are below it).
    explicit VisibilityBsp(std::size_t labels = 0) : intact_(labels, 0) {}
    /// Back to one leaf that holds nothing.
    void clear();

    /// Inserts the projection of source `label` (counter-clockwise; lines[k] the line of its edge
    /// tagged k, inside > 0), nearer than every source inserted before it where depth says so.
    template <class Depth> void insert(int label, const Polygon2 &polygon, std::span<const Line> lines, const Depth &depth);
    /// Whether the last insert of `label` kept all of it (no fragment hidden or dropped) and no
    /// later insert took any of its leaves.
    bool intact(int label) const { return intact_[static_cast<std::size_t>(label)] != 0; }

    /// Down the tree with a polygon that lies behind everything inserted (a source that cannot
    /// block): leaf(node, fragment) for each fragment that reaches a leaf that holds nothing,
    /// or leaf(kWhole, fragment) where no labelled leaf lies below the node the fragment reached;
    /// fragments under leaves that all hold something are dropped.
    template <class Leaf> void descend_behind(const Polygon2 &polygon, Leaf &&leaf);

    const std::vector<Node> &nodes() const { return nodes_; }
    const Node &node(int k) const { return nodes_[static_cast<std::size_t>(k)]; }
    std::span<const Point2> cell(const Node &leaf) const { return {cells_.data() + leaf.first, leaf.count}; }
    const Extent &extent(int k) const { return extent_[static_cast<std::size_t>(k)]; }
    /// The leaf whose cell holds direction (u, v).
    int leaf_at(const Point2 &p) const;
    bool empty() const { return nodes_.empty(); }

    /// The bounding box and rounding scale of a fragment.
    static Shape measure(const Polygon2 &p);
    /// Throws std::logic_error (core/check.h) where an invariant above fails.
    void check() const;

  private:
    enum class Mode { insert, behind };
    template <Mode M, class Depth, class Leaf> void descend(int label, const Polygon2 &polygon, const Depth *depth, Leaf &&leaf);
    template <class Depth> bool settle(int leaf, int label, const Polygon2 &g, std::span<const Line> lines, const Depth &depth);
    template <class Depth> int new_leaf(int label, const Polygon2 *polygon, int parent, const Depth &depth);
    template <class Depth> static double highest(const Depth &depth, int label, const Point2 *p, std::size_t n) {
        // Over a convex fragment of a plane, 1 / height is affine in (u, v): the extremes are at
        // corners. A solid's height is the greatest of its front planes', a convex function: its
        // greatest is at a corner too.
        double h = 0;
        for (std::size_t k = 0; k < n; ++k) h = std::max(h, depth.depth(label, p[k]));
        return h;
    }
    template <class Depth> [[gnu::always_inline]] static Shape measure(const Depth *depth, int label, const Polygon2 &p) {
        Shape s = measure(p);
        if (depth) s.low = depth->lowest(label, p, s.box);
        return s;
    }

    struct Task {
        Task() {}  // not value-initialised: emplace_back() would zero all 64 corners
        int node = 0;
        Polygon2 poly;
    };
    std::vector<Node> nodes_;
    std::vector<Extent> extent_;  // per node: the bounding box of the labelled cells below it
    std::vector<Point2> cells_;
    std::vector<Task> stack_;
    std::vector<std::uint8_t> intact_;  // per label
    int dropped_ = 0;                   // fragments that descend() dropped (hidden, or slivers)
};

inline VisibilityBsp::Shape VisibilityBsp::measure(const Polygon2 &p) {
    double lx = p.v[0].x, ly = p.v[0].y, hx = lx, hy = ly;
    double scale = 1;
    for (int k = 0; k < p.n; ++k) {
        const double u = p.v[k].x, v = p.v[k].y;
        lx = std::min(lx, u), hx = std::max(hx, u), ly = std::min(ly, v), hy = std::max(hy, v);
        scale = std::max(scale, std::abs(u) + std::abs(v));
    }
    const Point2 lo(lx, ly), hi(hx, hy);
    return {{0.5 * (lo + hi), 0.5 * (hi - lo)}, kRelEps * scale, std::numeric_limits<double>::infinity()};
}

template <class Depth>
int VisibilityBsp::new_leaf(int label, const Polygon2 *polygon, int parent, const Depth &depth) {
    Node leaf;
    leaf.label = label;
    leaf.parent = parent;
    if (label >= 0) {
        leaf.first = static_cast<std::uint32_t>(cells_.size());
        leaf.count = static_cast<std::uint32_t>(polygon->n);
        cells_.insert(cells_.end(), polygon->v.begin(), polygon->v.begin() + polygon->n);
        leaf.top = highest(depth, label, polygon->v.data(), polygon->n);
    }
    nodes_.push_back(leaf);
    extent_.push_back(label >= 0 ? extent_of(polygon->v.data(), polygon->n) : Extent{});
    return static_cast<int>(nodes_.size()) - 1;
}

template <VisibilityBsp::Mode M, class Depth, class Leaf>
void VisibilityBsp::descend(int label, const Polygon2 &polygon, const Depth *depth, Leaf &&leaf) {
    stack_.resize(1);
    stack_[0].node = 0;
    copy(polygon, stack_[0].poly);
    Polygon2 buffers[2];
    Polygon2 *cur = &buffers[0], *front = &buffers[1];
    while (!stack_.empty()) {
        int at = stack_.back().node;
        copy(stack_.back().poly, *cur);
        stack_.pop_back();
        // What changes only when the fragment is cut: its least height, its rounding scale, and
        // its bounding box (centre and half extent), through which most lines are passed at once.
        Shape shape = measure(depth, label, *cur);
        // Down the tree while the fragment lies on one side of each line.
        for (;;) {
            const Node &node = nodes_[at];
            // Hidden everywhere below this node: by what its leaves hold (higher than all of it),
            // or (behind everything) by leaves that all hold something.
            bool hidden;
            if constexpr (M == Mode::behind) hidden = node.top < std::numeric_limits<double>::infinity();
            else hidden = shape.low >= node.top;
            if (hidden) {
                at = -1, ++dropped_;
                break;
            }
            if constexpr (M == Mode::behind) {
                if (extent_[at].misses(shape.box)) {  // nothing below this node hides any of it
                    at = kWhole;
                    break;
                }
            }
            if (node.front < 0) break;
            const int clear = shape.box.side(node.line, shape.eps);
            if (clear != 0) {
                at = clear > 0 ? node.front : node.back;
                continue;
            }
            // The part behind goes straight onto the stack (and off again if nothing is kept).
            stack_.emplace_back();
            Task &task = stack_.back();
            Cut cut;
            const int side = split(*cur, shape.eps, node.line, -1, *front, task.poly, &cut);
            if (side != 0) stack_.pop_back();
            else if (!surely_solid(cut, cut.back, shape.box) && sliver(task.poly)) stack_.pop_back(), ++dropped_;
            else task.node = node.back;
            if (side > 0) at = node.front;
            else if (side < 0) at = node.back;
            else {
                if (!surely_solid(cut, cut.front, shape.box) && sliver(*front)) {
                    at = -1, ++dropped_;
                    break;
                }
                at = node.front;
                std::swap(cur, front);
                shape = measure(depth, label, *cur);
            }
        }
        if (at != -1) leaf(at, *cur);
    }
}

template <class Depth>
void VisibilityBsp::insert(int label, const Polygon2 &polygon, std::span<const Line> lines, const Depth &depth) {
    const int dropped = dropped_;
    bool whole = true;
    descend<Mode::insert>(label, polygon, &depth, [&](int leaf, const Polygon2 &g) { whole &= settle(leaf, label, g, lines, depth); });
    intact_[static_cast<std::size_t>(label)] = whole && dropped_ == dropped;
}

template <class Leaf>
void VisibilityBsp::descend_behind(const Polygon2 &polygon, Leaf &&leaf) {
    struct NoDepth {
        double depth(int, const Point2 &) const { return 0; }
        double lowest(int, const Polygon2 &, const Box &) const { return 0; }
    };
    descend<Mode::behind>(-1, polygon, static_cast<const NoDepth *>(nullptr), [&](int at, const Polygon2 &g) {
        if (at == kWhole || nodes_[at].label < 0) leaf(at, g);
    });
}

template <class Depth>
bool VisibilityBsp::settle(int leaf, int label, const Polygon2 &g, std::span<const Line> lines, const Depth &depth) {
    const int old = nodes_[leaf].label;
    if (old >= 0) {
        Point2 centre(0.0);
        for (int k = 0; k < g.n; ++k) centre += g.v[k] / double(g.n);
        if (depth.depth(label, centre) >= depth.depth(old, centre)) return false;  // hidden here by what the leaf holds
        intact_[static_cast<std::size_t>(old)] = 0;
    }
    Polygon2 cell, inside, outside;
    if (old >= 0) {
        const Node &n = nodes_[leaf];
        cell.n = static_cast<int>(n.count);
        std::copy(cells_.begin() + n.first, cells_.begin() + n.first + n.count, cell.v.begin());
        std::fill(cell.tag.begin(), cell.tag.begin() + cell.n, -1);
    }
    int current = leaf;
    unsigned done = 0;  // the source's edges already in the chain
    for (int k = 0; k < g.n; ++k) {
        const int tag = g.tag[k];
        if (tag < 0 || (done >> tag & 1u)) continue;
        done |= 1u << tag;
        const Line line = lines[static_cast<std::size_t>(tag)];
        int outer = -1;
        if (old >= 0) {
            const int side = split(cell, tolerance(cell), line, -1, inside, outside);
            if (side > 0 || (side == 0 && sliver(outside))) {  // the line does not cut the cell
                if (side == 0) copy(inside, cell);
                continue;
            }
            if (side < 0) copy(cell, outside), inside.n = 0;
            outer = new_leaf(old, &outside, current, depth);
            copy(inside, cell);
        } else {
            outer = new_leaf(-1, nullptr, current, depth);
        }
        const int inner = new_leaf(-1, nullptr, current, depth);
        Node &node = nodes_[current];
        node.line = line;
        node.front = inner;
        node.back = outer;
        node.label = -1;
        current = inner;
    }
    Node &result = nodes_[current];
    result.label = label;
    result.first = static_cast<std::uint32_t>(cells_.size());
    result.count = static_cast<std::uint32_t>(g.n);
    result.top = highest(depth, label, g.v.data(), g.n);
    extent_[current] = extent_of(g.v.data(), g.n);
    cells_.insert(cells_.end(), g.v.begin(), g.v.begin() + g.n);
    // Tops only come down (what replaces a label is nearer over its fragment) and extents only
    // grow: update the chain and the ancestors until one does not change.
    bool chain = current != leaf;
    for (int k = nodes_[current].parent; k >= 0; k = nodes_[k].parent) {
        const Node &front = nodes_[nodes_[k].front], &back = nodes_[nodes_[k].back];
        const double top = std::max(front.top, back.top);
        const Extent &a = extent_[nodes_[k].front], &b = extent_[nodes_[k].back];
        const Extent e{glm::min(a.lo, b.lo), glm::max(a.hi, b.hi)};
        if (!chain && top == nodes_[k].top && e.lo == extent_[k].lo && e.hi == extent_[k].hi) break;
        nodes_[k].top = top;
        extent_[k] = e;
        if (k == leaf) chain = false;
    }
    return true;
}

}  // namespace lambert::formfactor::hemisphere
