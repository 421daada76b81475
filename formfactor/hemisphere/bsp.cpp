#include "formfactor/hemisphere/bsp.h"

#include <sstream>

namespace lambert::formfactor::hemisphere {

void VisibilityBsp::clear() {
    nodes_.clear();
    extent_.clear();
    cells_.clear();
    nodes_.push_back({});  // the root: one leaf, nothing seen
    extent_.push_back({});
}

int VisibilityBsp::leaf_at(const Point2 &p) const {
    int k = 0;
    while (nodes_[k].front >= 0) k = nodes_[k].line.side(p) > 0 ? nodes_[k].front : nodes_[k].back;
    return k;
}

void VisibilityBsp::check() const {
    CHECK_GT(nodes_.size(), std::size_t{0});
    CHECK_EQ(extent_.size(), nodes_.size());
    CHECK_EQ(nodes_[0].parent, -1);
    const int n = static_cast<int>(nodes_.size());
    for (int k = 0; k < n; ++k) {
        const Node &node = nodes_[k];
        if (node.leaf()) {
            if (node.label < 0) {
                CHECK_EQ(node.top, std::numeric_limits<double>::infinity());
                continue;
            }
            CHECK_LT(static_cast<std::size_t>(node.label), intact_.size());
            CHECK_GE(node.count, 3u);
            CHECK_LE(std::size_t{node.first} + node.count, cells_.size());
            Polygon2 cell;
            cell.n = static_cast<int>(node.count);
            std::copy(cells_.begin() + node.first, cells_.begin() + node.first + node.count, cell.v.begin());
            const Extent e = extent_of(cell.v.data(), cell.n);
            const double size = glm::length(e.hi - e.lo) + std::abs(e.lo.x) + std::abs(e.lo.y);
            CHECK_GE(signed_area(cell), -kRelEps * (1 + size * size));  // counter-clockwise, up to rounding
            LAMBERT_CHECK(e.lo == extent_[k].lo && e.hi == extent_[k].hi);
            continue;
        }
        CHECK_GE(node.back, 0);
        CHECK_LT(node.front, n);
        CHECK_LT(node.back, n);
        CHECK_EQ(nodes_[node.front].parent, k);
        CHECK_EQ(nodes_[node.back].parent, k);
        CHECK_LE(std::abs(std::hypot(node.line.a, node.line.b) - 1), 1e-12);
        CHECK_EQ(node.top, std::max(nodes_[node.front].top, nodes_[node.back].top));
        const Extent &a = extent_[node.front], &b = extent_[node.back];
        LAMBERT_CHECK(extent_[k].lo == glm::min(a.lo, b.lo) && extent_[k].hi == glm::max(a.hi, b.hi));
    }
}

}  // namespace lambert::formfactor::hemisphere
