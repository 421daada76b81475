// Internal to formfactor/hemisphere/: where the change of the entries refined alone goes.
//
// A row's views tile what each of their points sees, so the first level's row sum is exact
// where those points' factors sum to a constant (1 in a closed enclosure). Where an entry is
// refined alone (or integrated again at the second level), its change d_j moves that sum, and
// the other entries' errors must sum to −Σ d_j: the correction Σ d_j goes back onto them.
// First in proportion to their error estimates (capped at their values where it takes away, so
// that none goes negative), and what those cannot hold in proportion to their values (an
// under-resolved edge shared with a neighbour leaves a little too much on every entry that
// fills the rest of the hemisphere). What each takes also counts in its error estimate.
#pragma once

#include <algorithm>
#include <span>
#include <utility>

namespace lambert::formfactor::hemisphere {

struct Redistribution {
    double correction = 0;  // Σ d_j: taken from the entries where positive, given where negative
    double s1 = 0, s2 = 0;  // the scales of the two weights

    /// The first weight of an entry of value F and error estimate E, and the second.
    double first_weight(double F, double E) const { return correction > 0 ? std::min(E, F) : E; }
    double second_weight(double F, double E) const { return correction > 0 ? F - first_weight(F, E) : F; }
    /// What the entry takes: its value becomes F − share, its estimate E + |share|.
    double share(double F, double E) const { return s1 * first_weight(F, E) + s2 * second_weight(F, E); }
};

/// The shares of `correction` over the entries (F_j, E_j), in their order: Σ share = correction
/// where their values allow (where it takes away: at most each entry's value; beyond Σ F, every
/// entry goes to 0).
Redistribution redistribute(double correction, std::span<const std::pair<double, double>> entries);

}  // namespace lambert::formfactor::hemisphere
