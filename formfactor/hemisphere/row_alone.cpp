// The `hemisphere` row: the bounds and guards on the views' estimates, and the entries refined
// alone, by Receiver instead of views (see row.h).
#include "formfactor/analytic.h"
#include "formfactor/hemisphere/row.h"
#include "formfactor/hemisphere/tolerances.h"
#include "formfactor/refinement.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace lambert::formfactor::hemisphere {

namespace {

constexpr int kMaxRegions = 1024;  // regions of each entry refined alone

/// A cell of an entry refined alone.
struct EntryCell {
    Region region;
    std::vector<std::uint32_t> occluders;  // in its shaft to A_j
    std::array<double, 4> child_rules;
    double fine, error;
};

/// The largest distance between two corners of a region.
double size_of(const Region &r) {
    const auto c = r.corners.span();
    double size = 0;
    for (std::size_t a = 0; a < c.size(); ++a)
        for (std::size_t b = a + 1; b < c.size(); ++b) size = std::max(size, glm::length(c[a] - c[b]));
    return size;
}

}  // namespace

/// Entry j's error estimate from the views' cells where its plane cuts patch i (kinked), and not
/// along the row's cuts: in a cell that the plane cuts, f_j is 0 behind it and between 0 and the
/// unoccluded factor u_j in front, so the true integral and the rules' value (of f_j at points,
/// with positive weights) both lie between 0 and U, ∫ u_j over the cell's front part: the cell's
/// error is at most max(value, U − value). U is taken by the 3 × 3 Gauss rule over the front part
/// (u_j is smooth there), plus |Q3 − Q2|. In the cells the plane does not cut, f_j is smooth and
/// their estimates stand.
double RowIntegrator::kink_bound(std::uint32_t j, const std::vector<std::size_t> &active) {
    const Plane plane = plane_j(j);
    const Receiver receiver = receiver_of(j);
    const double eps = patch_i_.rel_eps(), whole = patch_i_.area();
    double bound = 0;
    std::vector<Polygon3> parts;
    for (std::size_t k : active) {
        const Cell &c = cells_[k];
        const double value = value_at(c.fine, j);
        const auto corners = c.region.corners.span();
        if (!cuts(plane, corners, eps) || receiver.empty()) {
            bound += value_at(c.error, j);
            continue;
        }
        front_part(corners, plane, parts);
        double q[2] = {0, 0};
        for (const Polygon3 &part : parts) {
            const double fraction = glm::length(vector_area(part.span())) / whole;
            for (int order : {2, 3}) {
                quadrature::patch_rule(part.span(), order, nodes_);
                for (const quadrature::Node &node : nodes_) q[order - 2] += node.w * fraction * analytic::contour_sum(node.x, patch_i_.normal, receiver.polygon());
            }
        }
        bound += std::max(value, q[1] - value) + std::abs(q[1] - q[0]);
    }
    return bound;
}

/// Whether some point of the views' fine rule in cell c saw a shadow on A_j: where none did, the
/// rule equals the unoccluded one (f_j ≤ f0_j at every point, with positive weights).
bool RowIntegrator::views_saw_shadow(const Cell &c, std::uint32_t j, Receiver &receiver) {
    const std::array<Region, 4> children = split(c.region);
    for (int m = 0; m < 4; ++m) {
        quadrature::patch_rule(children[m].corners.span(), 2, nodes_);
        double f0 = 0;
        for (const quadrature::Node &node : nodes_) f0 += node.w * receiver.visible_factor(node.x, patch_i_.normal, {}, g_);
        if (value_at(c.child_rules[m], j) < f0 * children[m].fraction * (1 - kValueMargin)) return true;
    }
    return false;
}

/// Σ of the values of entry j's cells whose shafts hold occluders while no point of the views
/// saw a shadow on A_j (see refine_entry): what such shadows can take away at most.
double RowIntegrator::unsampled_shadows(std::uint32_t j, const std::vector<std::size_t> &active) {
    if (clear(j)) return 0;
    const Plane plane = plane_j(j);
    Receiver receiver = receiver_of(j);
    if (receiver.empty()) return 0;
    bool have_candidates = false;
    double bound = 0;
    for (std::size_t k : active) {
        const Cell &c = cells_[k];
        const double fine = value_at(c.fine, j);
        if (fine <= 0 || views_saw_shadow(c, j, receiver)) continue;
        if (!have_candidates) {
            candidates_of_.of(j, receiver, candidates_), have_candidates = true;
            if (candidates_.empty()) return 0;
        }
        shaft_occluders(g_, c.region.corners.span(), plane, receiver.polygon(), candidates_, occluders_);
        if (!occluders_.empty()) bound += fine;
    }
    return bound;
}

/// One entry's integral refined alone: the cell that contributes most to E_j is split while E_j
/// exceeds the tolerance, f_j coming from Receiver (exact visibility through the occluders in the
/// cell's shaft to A_j) instead of whole views. It starts from the views' final cells, or afresh
/// where their rules cannot resolve f_j (find_afresh) or A_j's plane cuts patch i elsewhere than
/// along the row's cuts (kinked): then over pieces of patch i in which f_j has no jump or kink
/// and its singular points are corners (front_pieces), each split once whatever its estimates
/// say, as the views' second level is for the entries near patch i (at one piece's 20 points the
/// shadows of nearby blockers can fall between them).
void RowIntegrator::refine_entry(std::uint32_t j, const std::vector<std::size_t> &active, double tolerance, double &F, double &E) {
    const Normal3 &ni = patch_i_.normal;
    const Plane plane = plane_j(j);
    Receiver receiver = receiver_of(j);
    if (receiver.empty()) return;
    std::vector<std::uint32_t> candidates;
    if (!clear(j)) candidates_of_.of(j, receiver, candidates);
    // `shadowed` is or-ed with whether some point saw an occluder's shadow on A_j.
    auto rule = [&](const Region &r, std::span<const std::uint32_t> occluders, bool &shadowed) {
        quadrature::patch_rule(r.corners.span(), 2, nodes_);
        double sum = 0;
        for (const quadrature::Node &node : nodes_) {
            bool s = false;
            sum += node.w * receiver.visible_factor(node.x, ni, occluders, g_, &s);
            shadowed |= s;
        }
        return sum * r.fraction;
    };
    // A cell whose shaft holds occluders while none of its points sees their shadow on A_j: the
    // shadow falls between the points, and the rules agree on the unoccluded value however much
    // of A_j it hides. The entry lies between 0 and that value, which becomes the cell's error
    // estimate until splits find the shadow or leave it out of the shafts.
    auto unsampled_shadow = [&](EntryCell &e, bool shadowed) {
        if (!shadowed && !e.occluders.empty()) e.error = std::max(e.error, e.fine);
    };
    // Where A_j touches an edge of patch i, f_j has a logarithmic singularity along the contact,
    // and a cell on it can have rules that agree by chance: their errors go like h²(ln h + c),
    // which vanishes at some width h. Such a cell counts its whole value as its error until it
    // is at most an eighth of patch i's size.
    const Contact *touch = contact_of(j);
    auto on_contact = [&](EntryCell &e) {
        if (touch && size_of(e.region) > patch_i_.diameter / 8 &&
            segment_polygon_distance(touch->a, touch->b, e.region.corners.span(), ni) <= patch_i_.scene_eps)
            e.error = std::max(e.error, e.fine);
    };
    // A new cell over region r: its fine rule (its children's rules, by Receiver) against
    // `coarse` (its own rule, computed here when not given), with the occluders of its shaft
    // among `within`; `shadowed`: whether a given coarse rule's points saw a shadow.
    auto new_cell = [&](const Region &r, std::span<const std::uint32_t> within, std::optional<double> coarse, bool shadowed) {
        EntryCell e{r, {}, {}, 0, 0};
        shaft_occluders(g_, r.corners.span(), plane, receiver.polygon(), within, e.occluders);
        if (!coarse) coarse = rule(r, e.occluders, shadowed);
        const std::array<Region, 4> children = split(r);
        for (int m = 0; m < 4; ++m) e.fine += e.child_rules[m] = rule(children[m], e.occluders, shadowed);
        e.error = std::abs(e.fine - *coarse);
        unsampled_shadow(e, shadowed);
        on_contact(e);
        return e;
    };

    std::vector<EntryCell> cells;
    RefinementTotals total;
    auto count = [&](EntryCell e) {
        total.value += e.fine, total.error += e.error;
        cells.push_back(std::move(e));
    };
    std::vector<Polygon3> parts;
    const bool afresh = (touch && !touch->cuts.empty()) || (kinked(j) && !front_part(patch_i_.polygon, plane, parts));
    if (afresh) {
        const std::vector<Region> roots = uncovered(front_pieces(patch_i_, plane, row_cuts_, touch));
        alone_.push_back({j, static_cast<int>(roots.size()), 0});
        for (const Region &root : roots)
            for (const Region &r : split(root)) count(new_cell(r, candidates, std::nullopt, false));
    } else {
        alone_.push_back({j, 0, 0});
        for (std::size_t k : active) {
            const Cell &c = cells_[k];
            EntryCell e{c.region, {}, {}, value_at(c.fine, j), value_at(c.error, j)};
            for (int m = 0; m < 4; ++m) e.child_rules[m] = value_at(c.child_rules[m], j);
            shaft_occluders(g_, c.region.corners.span(), plane, receiver.polygon(), candidates, e.occluders);
            if (!e.occluders.empty() && e.fine > 0) unsampled_shadow(e, views_saw_shadow(c, j, receiver));
            on_contact(e);
            count(std::move(e));
        }
    }
    total.regions = static_cast<int>(cells.size());
    const std::vector<std::size_t> leaves = refine_worst_first(
        cells, total, [&](const RefinementTotals &t) { return t.error > tolerance && t.regions + 3 <= kMaxRegions; },
        [&](std::size_t worst, std::vector<EntryCell> &out) {
            const std::array<Region, 4> children = split(out[worst].region);
            const std::array<double, 4> coarse = out[worst].child_rules;
            const std::vector<std::uint32_t> parent = std::move(out[worst].occluders);
            for (int m = 0; m < 4; ++m) out.push_back(new_cell(children[m], parent, coarse[m], false));
        });
    // Summed afresh in cell order (the running sums drift by rounding).
    F = 0, E = 0;
    for (std::size_t k : leaves) F += cells[k].fine, E += cells[k].error;
    alone_.back().regions = total.regions;
}

std::string RowIntegrator::describe(std::uint32_t j) const {
    std::ostringstream s;
    if (j == i_ || j >= mesh_.radiating_patches || !faces_each_other(mesh_, g_, i_, j)) return "no entry: the patches do not face each other";
    if (far(j)) {
        s << "clear (no blocker in its shaft from patch i) and at least patch i's size away: integrated alone by the\n"
             "  contour formula at a 3 × 3 Gauss rule over patch i, |Q3 − Q2| (the 2 × 2 rule's difference) as its error";
        return s.str();
    }
    s << (clear(j) ? "clear (no blocker in its shaft from patch i): the contour formula at each of the views' points"
                   : "in the views: the exact visible factor at each of their points");
    s << (near_.empty() || !near_[j] ? ",\n  the first level's (each piece's 2 × 2 rule and its quarters')"
                                     : ",\n  the second level's (each piece's quarters' 2 × 2 rules and their quarters')");
    if (!row_cuts_.empty())
        s << "; patch i cut into " << pieces(patch_i_, row_cuts_).size() << " pieces along " << row_cuts_.size() << " planes of blockers standing on it";
    const auto alone = std::find_if(alone_.begin(), alone_.end(), [&](const Alone &a) { return a.j == j; });
    if (alone == alone_.end()) {
        if (std::find(kink_bounded_.begin(), kink_bounded_.end(), j) != kink_bounded_.end())
            s << ";\n  A_j's plane cuts patch i: each cell it cuts counts max(value, U - value) as its error, U the\n"
                 "  unoccluded factor from the cell's part in front of A_j (kink_bound)";
        return s.str();
    }
    s << ";\n  then refined alone (Receiver: the occluders in each region's shaft, clipped and subtracted),\n  ";
    if (alone->pieces == 0) s << "from the views' regions";
    else {
        s << "afresh over " << alone->pieces << " pieces of patch i (";
        const char *sep = "";
        if (const Contact *c = contact_of(j); c && !c->cuts.empty()) s << sep << "A_j touches part of an edge or chord of patch i", sep = "; ";
        if (kinked(j)) s << sep << "A_j's plane cuts patch i", sep = "; ";
        s << ")";
    }
    s << ", " << alone->regions << " regions at the end";
    return s.str();
}

}  // namespace lambert::formfactor::hemisphere
