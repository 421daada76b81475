// Internal to formfactor/: the per-pair and per-row estimators (the per-patch geometry they
// share is patch_geometry.h).
#pragma once

#include "formfactor/formfactor.h"
#include "formfactor/patch_geometry.h"
#include "formfactor/shaft.h"

#include <array>
#include <span>
#include <vector>

namespace lambert::formfactor {

/// separation_order for patches i and j.
int hybrid_order(const PatchGeometry &g, const PatchMesh &mesh, std::uint32_t i, std::uint32_t j);

struct RowEntry {
    std::uint32_t j;
    double F, E;
    double F_T = 0, E_T = 0;  // adaptive: F_ji and its error
};

/// The `adaptive` estimator's F_ij and F_ji (formfactor.h), from one integral over the smaller patch.
struct SymmetricEstimate {
    Estimate ij, ji;
};
SymmetricEstimate adaptive_pair(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::uint32_t j, const Options &options,
                                PairDebug *debug);

/// What hemisphere_row() tells of its work, if asked.
struct RowDebug {
    static constexpr std::uint32_t kNone = 0xffffffffu;
    int regions = 0;               // regions the views' integral ended with
    int refined = 0;               // entries refined alone after it
    std::vector<std::uint32_t> far;  // the entries integrated alone by the far rule, apart from the views (increasing j)
    std::vector<std::uint32_t> second;  // the entries of the views' second level (increasing j)
    std::uint32_t entry = kNone;   // in: an entry j to describe
    std::string how;               // out: how entry j was computed
};
/// The `hemisphere` estimator's row i (hemisphere/row.h): entries with F or E non-zero, increasing j.
/// With `lumped` (the patches [first, second) of an enclosure, enclosure_surface, where every
/// other patch can block): where its views hold every blocker, the row gives those patches as
/// one entry, at `first`, the rest of what each point sees (hemisphere::View), integrated and
/// estimated like any other entry; where that entry's estimate then exceeds the tolerance, the
/// row is computed again with them one by one.
std::vector<RowEntry> hemisphere_row(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const Options &options,
                                     RowDebug *debug = nullptr, std::pair<std::uint32_t, std::uint32_t> lumped = {0, 0});

Estimate estimate_pair(const PatchMesh &mesh, const PatchGeometry &geometry, std::uint32_t i, std::uint32_t j,
                       const Visibility &visibility, const Options &options, PairDebug *debug);
/// The rays the `rays` estimator shoots from patch i: stratified points lifted by `lift` along
/// the normal, stratified cosine-weighted directions, paired by a shuffle; from Rng(seed, hash(i)).
std::vector<Ray> shooting_rays(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, double lift, const Options &options);
/// The `rays` estimator's row i (entries with hits only, increasing j).
std::vector<RowEntry> shoot_row(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const Visibility &vis,
                                const Options &options);
/// Row i by the chosen method (entries with F or E non-zero, increasing j); for `adaptive` only
/// the entries j > i, with F_ji and its error in the entry's `F_T`, `E_T`.
/// `lumped`: for `hemisphere`, as hemisphere_row's.
std::vector<RowEntry> compute_row(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const Visibility &vis,
                                  const Options &options, std::pair<std::uint32_t, std::uint32_t> lumped = {0, 0});

}  // namespace lambert::formfactor
