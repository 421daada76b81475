// Internal to formfactor/hemisphere/: sparse rows, (j, value) sorted by j, as quadrature rules
// over a region of patch i give them (one value per entry the region's points saw).
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace lambert::formfactor::hemisphere {

using SparseRow = std::vector<std::pair<std::uint32_t, double>>;

/// Σ of the rows, into out (the same inputs sum in the same order: the same bits).
inline void add_rows(std::span<const SparseRow *const> rows, SparseRow &out) {
    out.clear();
    for (const SparseRow *r : rows) out.insert(out.end(), r->begin(), r->end());
    std::sort(out.begin(), out.end(), [](const auto &a, const auto &b) { return a.first < b.first; });
    std::size_t w = 0;
    for (std::size_t k = 0; k < out.size(); ++k) {
        if (w > 0 && out[w - 1].first == out[k].first) out[w - 1].second += out[k].second;
        else out[w++] = out[k];
    }
    out.resize(w);
}

/// visit(j, a_j − b_j) for every j in either row, increasing j.
template <class Visit>
void for_each_difference(const SparseRow &a, const SparseRow &b, Visit visit) {
    std::size_t p = 0, q = 0;
    while (p < a.size() || q < b.size()) {
        if (q == b.size() || (p < a.size() && a[p].first < b[q].first)) visit(a[p].first, a[p].second), ++p;
        else if (p == a.size() || b[q].first < a[p].first) visit(b[q].first, -b[q].second), ++q;
        else visit(a[p].first, a[p].second - b[q].second), ++p, ++q;
    }
}

/// Entry j of a row (0 where it has none).
inline double value_at(const SparseRow &r, std::uint32_t j) {
    const auto it = std::lower_bound(r.begin(), r.end(), j, [](const auto &e, std::uint32_t q) { return e.first < q; });
    return it != r.end() && it->first == j ? it->second : 0.0;
}

}  // namespace lambert::formfactor::hemisphere
