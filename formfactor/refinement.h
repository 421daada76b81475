// Internal to formfactor/: global adaptive refinement over cells of a patch (QUADPACK's
// strategy, as in Berntsen, Espelid & Genz's cubature): the cell with the largest error estimate
// is replaced by its children while the caller's stopping rule says go on. Shared by `adaptive`
// (one pair) and `hemisphere` (an entry refined alone).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace lambert::formfactor {

/// The running sums over the cells not yet split.
struct RefinementTotals {
    double value = 0, error = 0;
    int regions = 0;  // cells not split
};

/// Refines `cells` (each with `fine`, its value, and `error`, its estimate; all of them leaves
/// to start with, already counted in `total`): while more(total), the leaf of largest error (the
/// earliest of equal ones) is split by children(index, cells), which appends its children to
/// `cells` (it must copy what it needs of cells[index] before appending). Returns the indices of
/// the leaves at the end, increasing.
template <class Cell, class More, class Children>
std::vector<std::size_t> refine_worst_first(std::vector<Cell> &cells, RefinementTotals &total, More &&more, Children &&children) {
    std::vector<std::size_t> heap(cells.size());
    for (std::size_t k = 0; k < heap.size(); ++k) heap[k] = k;
    auto worse = [&](std::size_t p, std::size_t q) { return cells[p].error < cells[q].error || (cells[p].error == cells[q].error && p > q); };
    std::make_heap(heap.begin(), heap.end(), worse);
    while (!heap.empty() && more(static_cast<const RefinementTotals &>(total))) {
        std::pop_heap(heap.begin(), heap.end(), worse);
        const std::size_t worst = heap.back();
        heap.pop_back();
        total.value -= cells[worst].fine, total.error -= cells[worst].error;
        const std::size_t before = cells.size();
        children(worst, cells);
        for (std::size_t k = before; k < cells.size(); ++k) {
            total.value += cells[k].fine, total.error += cells[k].error;
            heap.push_back(k);
            std::push_heap(heap.begin(), heap.end(), worse);
        }
        total.regions += static_cast<int>(cells.size() - before) - 1;
    }
    std::sort(heap.begin(), heap.end());
    return heap;
}

}  // namespace lambert::formfactor
