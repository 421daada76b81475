// Internal to formfactor/hemisphere/: the occluder candidates of a row's entries, found once
// per row and kept: the patches in the shaft from patch i to the part of A_j in front of it.
// choose_views asks for every entry, the second level and phase 2 again for some.
#pragma once

#include "formfactor/patch_geometry.h"
#include "formfactor/receiver.h"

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

  private:
    /// The blockers in the shaft from patch i's part in front of A_j (`front`) to the part of
    /// A_j's tile (PatchGeometry::tile) in front of patch i, widened by twice its tolerance,
    /// found once per tile: they hold every blocker in the shaft to A_j (in the tile's, which
    /// holds it), and most tiles' shafts hold none, so their patches' shafts search no BVH.
    /// None where A_j has no tile or its shaft is flat.
    std::optional<std::span<const std::uint32_t>> of_tile(std::uint32_t j, const Polygon3 &front);

    static constexpr std::uint32_t kUnknown = 0xffffffffu, kNoTile = 0xfffffffeu;
    const PatchMesh &mesh_;
    const PatchGeometry &g_;
    std::uint32_t i_;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> of_entry_;  // per radiating patch: (first, count) in store_ (kUnknown: not yet asked)
    std::vector<std::uint32_t> store_;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> of_tile_;  // per tile: in tile_store_ (kUnknown, kNoTile)
    std::vector<std::uint32_t> tile_store_;
};

}  // namespace lambert::formfactor::hemisphere
