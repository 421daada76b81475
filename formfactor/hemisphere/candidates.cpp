#include "formfactor/hemisphere/candidates.h"

namespace lambert::formfactor::hemisphere {

void OccluderCandidates::of(std::uint32_t j, const Receiver &receiver, std::vector<std::uint32_t> &out) {
    out.clear();
    if (of_entry_.empty()) of_entry_.assign(mesh_.radiating_patches, {0, kUnknown});
    if (auto [first, count] = of_entry_[j]; count != kUnknown) {
        out.assign(store_.begin() + first, store_.begin() + first + count);
        return;
    }
    Shaft shaft;
    std::optional<std::span<const std::uint32_t>> near;
    if (shaft_of(j, receiver, shaft, near)) {
        if (!near) g_.bvh.collect(shaft, i_, j, out);
        else
            for (std::uint32_t k : *near)
                if (k != j && shaft.reaches(g_.polygon(k))) out.push_back(k);
    }
    store(j, out);
}

bool OccluderCandidates::shaft_of(std::uint32_t j, const Receiver &receiver, Shaft &shaft, std::optional<std::span<const std::uint32_t>> &near) {
    Polygon3 front;
    clip(g_.polygon(i_), plane_of(mesh_.patches[j]), 0.0, front);
    if (front.n < 3) return false;
    // The same as the BVH would give: what reaches into A_j's shaft reaches into its tile's
    // (none there: no shaft to build).
    near = of_tile(j, front);
    return !(near && near->empty()) && shaft.build(front.span(), receiver.polygon());
}

void OccluderCandidates::store(std::uint32_t j, std::span<const std::uint32_t> found) {
    of_entry_[j] = {static_cast<std::uint32_t>(store_.size()), static_cast<std::uint32_t>(found.size())};
    store_.insert(store_.end(), found.begin(), found.end());
}

std::optional<std::span<const std::uint32_t>> OccluderCandidates::of_tile(std::uint32_t j, const Polygon3 &front) {
    const int t = g_.tile[j];
    if (t < 0) return std::nullopt;
    if (of_tile_.empty()) of_tile_.assign(g_.tile_patches.size(), {0, kUnknown});
    auto &[first, count] = of_tile_[static_cast<std::size_t>(t)];
    if (count == kUnknown) {
        count = kNoTile;
        const Receiver receiver(g_.tile_polygon[static_cast<std::size_t>(t)], mesh_.patches[j].normal, plane_of(mesh_.patches[i_]));
        Shaft shaft;
        if (!receiver.empty() && shaft.build(front.span(), receiver.polygon())) {
            std::vector<std::uint32_t> found;
            g_.bvh.collect(shaft.widened(2 * shaft.tolerance()), i_, i_, found);
            first = static_cast<std::uint32_t>(tile_store_.size()), count = static_cast<std::uint32_t>(found.size());
            tile_store_.insert(tile_store_.end(), found.begin(), found.end());
        }
    }
    if (count == kNoTile) return std::nullopt;
    return std::span<const std::uint32_t>(tile_store_.data() + first, count);
}

}  // namespace lambert::formfactor::hemisphere
