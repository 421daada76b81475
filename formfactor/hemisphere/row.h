// Internal to formfactor/hemisphere/: one row of F by the `hemisphere` estimator.
//
//   F_ij = 1/A_i ∫_{A_i} f_j(x) dA_x,  f_j(x) = F(x → the part of A_j that x sees),
//
// where f(x) = (f_j(x))_j comes from one hidden-surface removal from x (hemisphere/view.h):
// every patch's visible part is known exactly, so the inner integrals of a whole row cost one
// tree instead of one shaft per pair. The outer integral is adaptive over A_i in two phases, with
// one rule: each region carries its 2 × 2 Gauss rule (coarse) and the sum of its four children's
// (fine), and entry j's error estimate is E_j = Σ over the regions of |fine_j − coarse_j| (the
// coarse rule's error: the usual conservative estimate for the fine value returned).
//
//  1. Views, in two levels over the row's pieces of patch i (the whole patch, or its pieces cut
//     along the planes of blockers standing on it, entry_geometry.h: a box resting across a
//     floor patch hides all of A_j from the points under it and maybe little from those beside
//     it, a jump no rule resolves; a slender patch's pieces are near squares of its width). The
//     first level gives every entry: each piece's own rule and its quarters' (20 points per
//     piece) over everything the views hold. The second splits a piece once for the entries
//     that need it there (64 points per piece), with views that hold only those entries and the
//     blockers in their shafts. Over every piece: an entry whose estimate exceeds the tolerance
//     (absolute, per entry), or whose cells phase 2 starts from whatever its estimate (a
//     contact, a kink). Over the pieces where it is so: an entry less than the piece's size away
//     (f_j is then near-singular at its first level's scale), and one with sharp shadows (an
//     occluder in its shaft so near the piece, compared with A_j, that its shadow's edge there
//     is narrower than half the piece). Where the views hold everything (most of what patch i
//     faces can block), the second level runs in the first level's trees, which give only its
//     entries (summing the others' parts was most of a view's cost among buildings), and every
//     entry that no point of the first level saw takes it there over every piece, unless the
//     blockers' umbrae hide it from all of patch i. Elsewhere, where the second level's trees
//     would hold most of what the first's do, every entry takes it over every piece in the first
//     level's trees; the entries that take it whatever their estimates (near, sharp, a contact or
//     a kink) take it also where no point of the first level saw them (light can fall between
//     every point as shadows can), unless one convex solid hides them from all of patch i.
//  2. Entries alone: each j whose E_j still exceeds the tolerance goes on from its cells by
//     itself (refine_entry), its f_j computed by Receiver (receiver.h: the occluders in the
//     region's shaft to A_j, clipped and subtracted) instead of by views: a few µs per point,
//     where a view costs milliseconds, and the entries left are a few percent of the row.
//     The region that contributes most to E_j is split (formfactor/refinement.h) until E_j is
//     within the tolerance or the region budget is spent. In an enclosed scene
//     (PatchGeometry::enclosed), where each point's factors sum to 1, what they change goes back
//     onto the row's other entries (redistribution.h), so that the row keeps its exact sum.
//
// A shadow can still fall between all of a cell's points: the rules then agree on the
// unoccluded value. Where a cell's shaft to A_j holds occluders and none of its points saw a
// shadow on A_j, the cell's error estimate is its whole value (the entry lies between 0 and
// it); this sends such entries on, and keeps phase 2 splitting until the shadow is found or the
// shafts are clear. An entry that touches an edge or chord of patch i along part of it is
// refined alone afresh over pieces of its own, cut also where the contact ends. One whose plane
// cuts patch i (f_j has a kink along the cut) but not along one of the row's cuts has the cells
// that the plane cuts bounded instead (kink_bound), and is refined alone afresh, over the part
// of patch i in front of it, where that bound exceeds the tolerance. Where an occluder's edge
// parallel to one of A_j's, or an occluder's face, lines up with A_j from points of patch i
// along a chord (kink_events), f_j kinks there and the rules can agree by chance, as they did
// on a louvre wall 3.4× short of the true error: the cells the chord crosses count what the
// kink adds to their error (kink_bound, kink_error: the jump in f_j's slope, measured across
// the chord, times the rules' exact error on a ramp), in phase 2 too, where a cell's error is at
// most what f_j's range allows (between 0 and the unoccluded factor: enclosing_bound). Where
// most of what patch i faces cannot block (PatchGeometry::blocks), the entries whose shafts hold
// no blocker take the contour formula directly and the trees hold only the rest
// (choose_views): those at least patch i's size away whose 2 × 2 and 3 × 3 Gauss rules agree
// closely are integrated alone by the latter, the others at each point of the views. No random
// numbers.
#pragma once

#include "formfactor/estimators.h"
#include "formfactor/hemisphere/candidates.h"
#include "formfactor/hemisphere/entry_geometry.h"
#include "formfactor/hemisphere/sparse_row.h"
#include "formfactor/hemisphere/view.h"
#include "formfactor/quadrature.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace lambert::formfactor::hemisphere {

/// A sphere about patch i or one of its pieces that holds it, and its diameter.
struct Sphere {
    Point3 centre;
    double radius, diameter;
};

class RowIntegrator {
  public:
    /// With `lumped` (an enclosure's patches, hemisphere_row), row i gives them as one entry
    /// where its views hold everything.
    RowIntegrator(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::pair<std::uint32_t, std::uint32_t> lumped = {0, 0});

    /// Row i, increasing j; nothing where the lumped entry's estimate exceeds its target after
    /// the views (it cannot be refined alone: hemisphere_row then goes without lumping).
    std::optional<std::vector<RowEntry>> integrate(double tolerance);

    /// How entry j of the row was computed (after integrate(); for --debug-pair).
    std::string describe(std::uint32_t j) const;
    /// Entries refined alone, the far entries (integrate_far), the views' regions at the end.
    int refined() const { return refined_; }
    std::vector<std::uint32_t> far_entries() const;
    std::vector<std::uint32_t> second_level_entries() const;
    int regions() const { return regions_; }

  private:
    /// A region and what the views' rules gave over it, per entry.
    struct Cell {
        Region region;
        std::array<SparseRow, 4> child_rules;
        SparseRow fine;
        SparseRow error;  // |fine_j − coarse_j|
    };
    struct Clear {  // an entry whose shaft holds nothing that can block
        std::uint32_t j;
        int n;
        std::array<Point3, 5> polygon;  // A_j's part in front of i's plane (a quad cut once)
        Plane plane;                    // A_j's
        std::span<const Point3> corners() const { return {polygon.data(), static_cast<std::size_t>(n)}; }
    };
    /// An entry's shaft from patch i: holds something that can block (or the entry is not in
    /// the row); holds nothing (the entry in clear_); holds nothing and the entry far enough
    /// that its 2 × 2 and 3 × 3 rules agree (in far_).
    enum class Clearance : std::uint8_t { blocked, clear, far };
    /// Where an entry stands in the views' integral: not (yet) in the row; in it, to take its
    /// share of the phase-2 correction; or refined alone, its value final.
    enum class EntryState : std::uint8_t { absent, in_row, refined_alone };
    struct Alone {  // an entry refined alone (refine_entry)
        std::uint32_t j;
        int pieces;   // afresh over this many pieces of patch i; 0: from the views' regions
        int regions;  // regions at the end
    };

    // What the views hold (row.cpp).
    bool lumped(std::uint32_t j) const { return j >= lumped_.first && j < lumped_.second; }
    bool choose_views(double tolerance);
    bool integrate_far(const Clear &c, double tolerance);
    /// `a`: a lower bound on the distance between the occluder and patch i or its piece.
    bool sharp_occluder(std::uint32_t j, std::uint32_t k, const Sphere &of_i, double a) const;
    bool sharp_occluder(std::uint32_t j, std::uint32_t k) const {
        return sharp_occluder(j, k, patch_sphere_, separation(i_, k));
    }
    std::optional<std::uint32_t> sharpest_occluder(std::uint32_t j, const Receiver &receiver);
    bool hidden_by_one_shell(std::uint32_t j);
    /// The same for A_j's part in front of patch i and the occluders in its shaft.
    bool hidden_by_one_shell(const Receiver &receiver, std::span<const std::uint32_t> candidates) const;
    bool hidden_from_patch_i(std::uint32_t j);
    bool second_everywhere(std::uint32_t j) const;
    bool near_or_sharp(std::uint32_t j);
    void second_pieces(std::uint32_t j, std::vector<std::uint32_t> &out);
    bool sharp(std::uint32_t j);
    /// A lower bound on the distance between patches a and b, from spheres about their centroids.
    double separation(std::uint32_t a, std::uint32_t b) const;
    double separation(std::uint32_t j) const { return separation(i_, j); }
    bool clear(std::uint32_t j) const { return !clearance_.empty() && clearance_[j] != Clearance::blocked; }
    bool far(std::uint32_t j) const { return !clearance_.empty() && clearance_[j] == Clearance::far; }

    // The entries' geometry against patch i (entry_geometry.h).
    Plane plane_j(std::uint32_t j) const { return plane_of(mesh_.patches[j]); }
    bool cuts_patch_i(std::uint32_t j) const;
    bool kinked(std::uint32_t j) const { return hemisphere::kinked(patch_i_, plane_j(j), row_cuts_); }
    void find_row_cuts();
    void find_feet();
    /// The regions not under a foot (rests_on): those under one touch it and see nothing.
    std::vector<Region> uncovered(std::vector<Region> regions) const;
    void find_afresh();
    const Contact *contact_of(std::uint32_t j) const;
    /// kink_events over the occluders in entry j's shaft (their faces where they belong to one:
    /// a face's inner seams are no edges of what it hides), into kinks_; whether there are any.
    bool find_kinks(std::uint32_t j);
    std::span<const Plane> kinks_of(std::uint32_t j) const;
    /// The slope jumps across entry j's kinks (kink_bound measures them; −1 where not yet).
    std::span<double> jumps_of(std::uint32_t j);
    /// The widths of the bands over which entry j's kinks spread (kink_events; 0: sharp).
    std::span<const double> widths_of(std::uint32_t j) const;
    /// What entry j's kinks that cross region r add to its error estimate (kink_error each),
    /// measuring the jumps not yet measured.
    double kink_terms(std::uint32_t j, const Region &r, Receiver &receiver);
    Receiver receiver_of(std::uint32_t j) const;

    // The views' two levels (row.cpp).
    SparseRow rule(const Region &r, bool second);
    Cell make_cell(const Region &r, const SparseRow &coarse, bool second);
    std::optional<std::vector<RowEntry>> integrate_views(const std::vector<Region> &roots, double tolerance);
    template <class Wanted> void add_level(const std::vector<std::size_t> &level, Wanted &&wanted);
    void enter(std::uint32_t j) {
        if (state_[j] == EntryState::absent) state_[j] = EntryState::in_row, entries_.push_back(j);
    }
    void add_unseen_entries();
    void choose_second_level(double tolerance);
    template <class Everywhere> void add_unseen_to_second_level(Everywhere &&everywhere);
    void integrate_second_level();
    void bound_singular_entries(double tolerance);
    std::vector<std::size_t> cells_of(std::uint32_t j) const;
    bool refine_and_redistribute(double tolerance);
    std::vector<RowEntry> assemble_row();

    // Entries alone (row_alone.cpp).
    double kink_bound(std::uint32_t j, const std::vector<std::size_t> &active, double tolerance);
    double enclosing_bound(std::uint32_t j, const Region &r, double value, const Receiver &receiver);
    double slope_jump(std::uint32_t j, const Plane &h, double width, Receiver &receiver, std::span<const double> along);
    bool views_saw_shadow(const Cell &c, std::uint32_t j, Receiver &receiver);
    double unsampled_shadows(std::uint32_t j, const std::vector<std::size_t> &active);
    void refine_entry(std::uint32_t j, const std::vector<std::size_t> &active, double tolerance, double &F, double &E);

    const PatchMesh &mesh_;
    const PatchGeometry &g_;
    std::uint32_t i_;
    RowPatch patch_i_;
    Sphere patch_sphere_;
    OccluderCandidates candidates_of_;
    int refined_ = 0, viewed_ = 0, regions_ = 0;
    std::pair<std::uint32_t, std::uint32_t> lumped_;  // patches given as one entry, at the first (none where first == second)

    // choose_views:
    std::vector<Clear> clear_;
    std::vector<Clearance> clearance_;    // per radiating patch (empty where it keeps no shafts)
    std::vector<RowEntry> far_;           // integrate_far(), increasing j
    std::vector<std::uint8_t> sharp_;     // per radiating patch: sharp() (kUnknown: not yet found; empty: none asked)
    static constexpr std::uint8_t kUnknown = 2;
    std::vector<std::uint8_t> include_, in_views_;  // the patches the views hold, the entries they give
    // The entries' geometry:
    std::vector<Plane> row_cuts_;          // find_row_cuts()
    std::vector<std::vector<Plane>> feet_;  // find_feet(): the sides of each foot resting on patch i
    std::vector<std::uint8_t> afresh_;     // find_afresh()
    std::vector<std::pair<std::uint32_t, Contact>> contacts_;  // find_afresh(): contact_of, increasing j
    struct Kinks {
        std::uint32_t j;
        std::vector<Plane> planes;
        std::vector<double> jumps;
        std::vector<double> widths;  // kink_events': the bands' widths, 0 for sharp kinks
    };
    std::vector<Kinks> kinks_;  // find_kinks(): kinks_of, increasing j
    const Kinks *kinks_entry(std::uint32_t j) const;  // entry j's, or null
    // The views' levels:
    std::optional<View> view_, near_view_;   // the first level's and second's
    std::vector<std::uint8_t> near_;         // per radiating patch: an entry of the second level
    std::vector<std::uint32_t> unseen_;      // entries no point of the first level saw, then those of them in the second level (add_unseen_to_second_level)
    bool second_in_view_ = false;            // the second level in the first level's trees (view_), not near_view_
    std::vector<std::vector<std::uint32_t>> second_at_;  // per piece (first_level_'s order): the entries of its second level, increasing j
    std::vector<std::uint8_t> second_here_, second_wanted_;  // per radiating patch, over the piece being split: in second_at_, and given by its views
    std::vector<Cell> cells_;                // the first level's cells, then the second level's
    std::vector<std::size_t> first_level_, second_level_;
    std::vector<Sphere> piece_spheres_;      // per piece
    std::vector<std::size_t> quarters_;      // per piece: its first second-level cell in cells_ (kNoQuarters: none)
    static constexpr std::size_t kNoQuarters = ~std::size_t{0};
    std::vector<double> value_, error_;      // per radiating patch: F_j and E_j so far
    std::vector<std::uint32_t> entries_;     // the j in the row (state_ in_row or refined_alone)
    std::vector<EntryState> state_;          // per patch
    double correction_ = 0;                  // Σ of the changes to go back onto the other entries
    // Phase 2:
    std::vector<Alone> alone_;
    std::vector<std::uint32_t> kink_bounded_;  // kinked entries whose views' cells kink_bound bounded
    // Scratch:
    std::vector<double> acc_;
    std::vector<std::uint8_t> in_rule_;  // per patch: in the rule being summed
    std::vector<std::uint32_t> touched_, candidates_, occluders_;
    std::vector<quadrature::Node> nodes_;
    SparseRow seen_;
};

}  // namespace lambert::formfactor::hemisphere
