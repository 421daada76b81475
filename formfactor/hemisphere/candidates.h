// Internal to formfactor/hemisphere/: the occluder candidates of a row's entries, found once
// per row and kept: the patches in the shaft from patch i to the part of A_j in front of it.
// choose_views asks for every entry, the second level and phase 2 again for some.
#pragma once

#include "formfactor/patch_geometry.h"
#include "formfactor/receiver.h"
#include "formfactor/shaft.h"

#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

namespace lambert::formfactor::hemisphere {

class OccluderCandidates {
  public:
    OccluderCandidates(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i) : mesh_(mesh), g_(g), i_(i) {}

    /// The occluders in the shaft from all of patch i's part in front of A_j to `receiver` (the
    /// part of A_j in front of patch i), into out.
    void of(std::uint32_t j, const Receiver &receiver, std::vector<std::uint32_t> &out);

    /// One occluder in that shaft, a `preferred` one where there is one, or none: as of() would
    /// give, without finding them all where A_j's tile's list holds them (its scan stops at the
    /// first; choose_views asks only whether an entry has an occluder and whether one of them
    /// casts sharp shadows). An entry found to have none is known (of() gives none at once).
    template <class Preferred>
    std::optional<std::uint32_t> find(std::uint32_t j, const Receiver &receiver, Preferred &&preferred);

  private:
    /// The blockers in the shaft from patch i's part in front of A_j (`front`) to the part of
    /// A_j's tile (PatchGeometry::tile) in front of patch i, widened by twice its tolerance,
    /// found once per tile: they hold every blocker in the shaft to A_j (in the tile's, which
    /// holds it), and most tiles' shafts hold none, so their patches' shafts search no BVH.
    /// None where A_j has no tile or its shaft is flat.
    std::optional<std::span<const std::uint32_t>> of_tile(std::uint32_t j, const Polygon3 &front);
    /// The shaft from patch i's part in front of A_j to `receiver` and A_j's tile's list, as of()
    /// searches them; false where the shaft holds nothing (flat, or an empty tile list).
    bool shaft_of(std::uint32_t j, const Receiver &receiver, Shaft &shaft, std::optional<std::span<const std::uint32_t>> &near);
    void store(std::uint32_t j, std::span<const std::uint32_t> found);

    static constexpr std::uint32_t kUnknown = 0xffffffffu, kNoTile = 0xfffffffeu;
    const PatchMesh &mesh_;
    const PatchGeometry &g_;
    std::uint32_t i_;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> of_entry_;  // per radiating patch: (first, count) in store_ (kUnknown: not yet asked)
    std::vector<std::uint32_t> store_;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> of_tile_;  // per tile: in tile_store_ (kUnknown, kNoTile)
    std::vector<std::uint32_t> tile_store_;
};

template <class Preferred>
std::optional<std::uint32_t> OccluderCandidates::find(std::uint32_t j, const Receiver &receiver, Preferred &&preferred) {
    if (of_entry_.empty()) of_entry_.assign(mesh_.radiating_patches, {0, kUnknown});
    std::vector<std::uint32_t> all;
    if (of_entry_[j].second != kUnknown) of(j, receiver, all);  // known: from the store
    else {
        Shaft shaft;
        std::optional<std::span<const std::uint32_t>> near;
        const bool any = shaft_of(j, receiver, shaft, near);
        if (any && near) {  // the tile's list: preferred ones first, stopping at the first found
            for (const bool pass : {true, false})
                for (std::uint32_t k : *near)
                    if (k != j && preferred(k) == pass && shaft.reaches(g_.polygon(k))) return k;
        } else if (any) {
            g_.bvh.collect(shaft, i_, j, all);  // no tile: all of them, as of() would find them
        }
        store(j, all);
    }
    for (std::uint32_t k : all)
        if (preferred(k)) return k;
    if (all.empty()) return std::nullopt;
    return all.front();
}

}  // namespace lambert::formfactor::hemisphere
