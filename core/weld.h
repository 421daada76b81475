// Welding points that coincide up to a tolerance, and the union–find both welding users need
// (patch meshing ties segments into classes; closed shells are components of patches).
#pragma once

#include "core/math.h"

#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>
#include <vector>

namespace lambert {

/// A cell of a uniform grid of points (integer coordinates), and its hash, for the grids that
/// find points near a point or a segment.
struct GridCell {
    std::int64_t x, y, z;
    bool operator==(const GridCell &) const = default;
};
struct GridCellHash {
    std::size_t operator()(const GridCell &c) const {
        const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v); };
        return static_cast<std::size_t>(u(c.x) * 73856093u ^ u(c.y) * 19349663u ^ u(c.z) * 83492791u);
    }
};

/// Merges points closer than eps. add(p) returns the id of a point already added within eps of
/// p (the first found, over the 27 grid cells around p's, each in the order of addition), or
/// appends p and returns its new id. Cells are 4·eps wide and counted from `origin` (a corner of
/// the points' bounding box), so that a cell index stays small whatever the coordinates.
class VertexWelder {
  public:
    VertexWelder(std::vector<Point3> &points, const Point3 &origin, double eps)
        : points_(points), origin_(origin), eps_(eps), cell_(4 * eps) {}
    std::uint32_t add(const Point3 &p) {
        const GridCell c = cell(p);
        for (std::int64_t dx = -1; dx <= 1; ++dx)
            for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dz = -1; dz <= 1; ++dz) {
                    const auto it = grid_.find({c.x + dx, c.y + dy, c.z + dz});
                    if (it == grid_.end()) continue;
                    for (std::uint32_t id : it->second)
                        if (glm::length(points_[id] - p) <= eps_) return id;
                }
        const auto id = static_cast<std::uint32_t>(points_.size());
        points_.push_back(p);
        grid_[c].push_back(id);
        return id;
    }

  private:
    GridCell cell(const Point3 &p) const {
        const Vector3 q = (p - origin_) / cell_;
        return {static_cast<std::int64_t>(std::floor(q.x)), static_cast<std::int64_t>(std::floor(q.y)),
                static_cast<std::int64_t>(std::floor(q.z))};
    }
    std::vector<Point3> &points_;
    Point3 origin_;
    double eps_, cell_;
    std::unordered_map<GridCell, std::vector<std::uint32_t>, GridCellHash> grid_;
};

/// Disjoint sets over [0, size()) with path halving; unite(a, b) makes the smaller root the
/// representative, so find() gives each set's least element whatever the order of the unions.
class UnionFind {
  public:
    explicit UnionFind(std::size_t n = 0) : parent_(n) { std::iota(parent_.begin(), parent_.end(), std::size_t(0)); }
    /// A new singleton set; its id.
    std::size_t add() {
        parent_.push_back(parent_.size());
        return parent_.size() - 1;
    }
    std::size_t find(std::size_t x) {
        while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
        return x;
    }
    void unite(std::size_t a, std::size_t b) {
        a = find(a), b = find(b);
        if (a != b) parent_[std::max(a, b)] = std::min(a, b);
    }
    std::size_t size() const { return parent_.size(); }

  private:
    std::vector<std::size_t> parent_;
};

}  // namespace lambert
