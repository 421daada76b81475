// The `hemisphere` row: the bounds and guards on the views' estimates, and the entries refined
// alone, by Receiver instead of views (see row.h).
#include "formfactor/analytic.h"
#include "formfactor/hemisphere/row.h"
#include "formfactor/hemisphere/tolerances.h"
#include "formfactor/refinement.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

namespace lambert::formfactor::hemisphere {

namespace {

constexpr int kMaxRegions = 1024;  // regions of each entry refined alone
// Where slope_jump measures a kink's jump: the chord's middle (a first look), then near its ends;
// all three where nothing was measured yet.
constexpr double kMiddle[] = {0.5}, kEnds[] = {0.1, 0.9}, kAlong[] = {0.1, 0.5, 0.9};

/// A cell of an entry refined alone.
struct EntryCell {
    Region region;
    std::vector<std::uint32_t> occluders;  // in its shaft to A_j
    std::array<double, 4> child_rules;
    double fine, error;
};

/// Whether one of the planes cuts the region (corners more than kRelEps of its size on both sides).
bool crosses_kink(std::span<const Point3> corners, std::span<const Plane> kinks) {
    double size = 0;
    for (const Point3 &p : corners) size = std::max(size, glm::length(p - corners[0]));
    return std::any_of(kinks.begin(), kinks.end(), [&](const Plane &h) { return cuts(h, corners, kRelEps * size); });
}

/// The largest distance between two corners of a region.
double size_of(const Region &r) {
    const auto c = r.corners.span();
    double size = 0;
    for (std::size_t a = 0; a < c.size(); ++a)
        for (std::size_t b = a + 1; b < c.size(); ++b) size = std::max(size, glm::length(c[a] - c[b]));
    return size;
}

/// ∫ max(0, h.side(x)) dA over a convex polygon: its part in front of h, by its area and centroid.
double ramp_integral(std::span<const Point3> polygon, const Plane &h) {
    Polygon3 front;
    clip(polygon, h, 0.0, front);
    if (front.n < 3) return 0;
    double area = 0;
    Vector3 moment(0.0);
    for (int k = 1; k + 1 < front.n; ++k) {
        const double a = glm::length(glm::cross(front.v[k] - front.v[0], front.v[k + 1] - front.v[0])) / 2;
        area += a, moment += a * (front.v[0] + front.v[k] + front.v[k + 1]) / 3.0;
    }
    return area > 0 ? area * std::max(0.0, h.side(moment / area)) : 0.0;
}

/// The 2 × 2 Gauss rule of max(0, h.side(x)) over region r, as the views' rules weigh it.
double ramp_rule(const Region &r, const Plane &h, std::vector<quadrature::Node> &nodes) {
    quadrature::patch_rule(r.corners.span(), 2, nodes);
    double sum = 0;
    for (const quadrature::Node &node : nodes) sum += node.w * std::max(0.0, h.side(node.x));
    return sum * r.fraction;
}

}  // namespace

/// The jump Δ in f_j's slope across kink plane h (kink_events): near the chord, f_j = g + Δ ·
/// max(0, h.side(x)) with g smooth. Measured by one-sided differences of f_j (Receiver) across
/// the chord at the points `along` it (fractions of its length), 10⁻⁶ of patch i's size to each
/// side, or the band's width where the kink spreads over one (a nearly parallel pair of edges);
/// the largest magnitude is returned, per unit of h.side.
double RowIntegrator::slope_jump(std::uint32_t j, const Plane &h, double width, Receiver &receiver, std::span<const double> along) {
    const std::optional<Chord> c = chord(patch_i_, h);
    if (!c) return 0;
    const Normal3 &ni = patch_i_.normal;
    Vector3 across = h.n - glm::dot(h.n, ni) * ni;  // across the chord in patch i's plane, towards h's front
    const double rate = glm::length(across);        // h.side's change per unit length along it
    if (rate <= 0) return 0;
    across /= rate;
    const double step = std::max(1e-6 * patch_i_.diameter, width);
    candidates_of_.of(j, receiver, candidates_);
    double jump = 0;
    for (const double t : along) {
        const Point3 m = (*c)[0] + t * ((*c)[1] - (*c)[0]);
        const double f0 = receiver.visible_factor(m - step * across, ni, candidates_, g_), f1 = receiver.visible_factor(m, ni, candidates_, g_),
                     f2 = receiver.visible_factor(m + step * across, ni, candidates_, g_);
        jump = std::max(jump, std::abs((f2 - f1) - (f1 - f0)) / (step * rate));
    }
    return jump;
}

/// What a kink of slope jump Δ along plane h adds to a cell's error beyond what its rules'
/// difference shows: the fine rule F errs on Δ · max(0, h.side) by Δ · (F(ramp) − ∫ramp), and Δ's
/// part of the rules' difference, Δ · (F − C)(ramp), may cancel g's. Both exact for the ramp.
double kink_error(const Region &cell, const Plane &h, double jump, double patch_area, std::vector<quadrature::Node> &nodes) {
    double fine = 0;
    for (const Region &c : split(cell)) fine += ramp_rule(c, h, nodes);
    const double coarse = ramp_rule(cell, h, nodes), exact = ramp_integral(cell.corners.span(), h) / patch_area;
    return jump * (std::abs(fine - exact) + std::abs(fine - coarse));
}

double RowIntegrator::kink_terms(std::uint32_t j, const Region &r, Receiver &receiver) {
    const std::span<const Plane> kinks = kinks_of(j);
    const std::span<double> jumps = jumps_of(j);
    const std::span<const double> widths = widths_of(j);
    double sum = 0;
    for (std::size_t m = 0; m < kinks.size(); ++m) {
        if (!crosses_kink(r.corners.span(), kinks.subspan(m, 1))) continue;
        if (jumps[m] < 0) jumps[m] = slope_jump(j, kinks[m], widths[m], receiver, kAlong);
        sum += kink_error(r, kinks[m], jumps[m], patch_i_.area(), nodes_);
    }
    return sum;
}

/// max(value, U − value) + |Q3 − Q2| for entry j over region r, U the unoccluded factor from
/// r's part in front of A_j's plane (3 × 3 Gauss rule, |Q3 − Q2| its error): f_j lies between 0
/// and the unoccluded factor at every point, so the region's integral and its rules' value
/// (positive weights) both lie in [0, U], whatever kinks and shadows f_j has there.
double RowIntegrator::enclosing_bound(std::uint32_t j, const Region &r, double value, const Receiver &receiver) {
    std::vector<Polygon3> parts;
    if (cuts(plane_j(j), r.corners.span(), patch_i_.rel_eps())) front_part(r.corners.span(), plane_j(j), parts);
    else parts.assign(1, r.corners);
    const double whole = patch_i_.area();
    double q[2] = {0, 0};
    for (const Polygon3 &part : parts) {
        const double fraction = glm::length(vector_area(part.span())) / whole;
        for (int order : {2, 3}) {
            quadrature::patch_rule(part.span(), order, nodes_);
            for (const quadrature::Node &node : nodes_) q[order - 2] += node.w * fraction * analytic::contour_sum(node.x, patch_i_.normal, receiver.polygon());
        }
    }
    return std::max(value, q[1] - value) + std::abs(q[1] - q[0]);
}

/// Entry j's error estimate from the views' cells where f_j has a kink that the cells' rules do
/// not resolve: where A_j's plane cuts patch i (kinked), and not along the row's cuts, and along
/// the occluders' kinks (kinks_of, kink_events). In a cell that A_j's plane cuts, f_j is 0 behind
/// it and between 0 and the unoccluded factor u_j in front, so the true integral and the rules'
/// value (of f_j at points, with positive weights) both lie between 0 and U, ∫ u_j over the
/// cell's front part: the cell's error is at most max(value, U − value). U is taken by the 3 × 3
/// Gauss rule over the front part (u_j is smooth there), plus |Q3 − Q2|. The same bound holds in
/// a cell that an occluder's kink crosses (with U over the whole cell). Where the entry's
/// estimate with these bounds is within the tolerance they stand; otherwise each kink adds its
/// kink_error over the cells it crosses, with Δ measured at the chord's middle (twice that taken)
/// and, where that is above a hundredth of the tolerance, near its ends too, the largest taken
/// (Δ varies along the chord with the length of the edges' overlap). In the other cells f_j is
/// smooth and their estimates stand.
double RowIntegrator::kink_bound(std::uint32_t j, const std::vector<std::size_t> &active, double tolerance) {
    const Plane plane = plane_j(j);
    Receiver receiver = receiver_of(j);
    const double eps = patch_i_.rel_eps(), whole = patch_i_.area();
    const std::span<const Plane> kinks = kinks_of(j);
    const std::span<double> jumps = jumps_of(j);
    const std::span<const double> widths = widths_of(j);
    auto enclosing = [&](const Cell &c) { return enclosing_bound(j, c.region, value_at(c.fine, j), receiver); };
    double bound = 0, kinked_cells = 0;
    std::vector<double> ramp(kinks.size(), 0.0);  // Σ kink_error with Δ = 1 over the cells each kink crosses
    for (std::size_t k : active) {
        const Cell &c = cells_[k];
        const auto corners = c.region.corners.span();
        if (receiver.empty()) {
            bound += value_at(c.error, j);
        } else if (cuts(plane, corners, eps)) {
            bound += enclosing(c);
        } else if (value_at(c.fine, j) > 0 && crosses_kink(corners, kinks)) {
            kinked_cells += enclosing(c);
            for (std::size_t m = 0; m < kinks.size(); ++m)
                if (crosses_kink(corners, kinks.subspan(m, 1))) ramp[m] += kink_error(c.region, kinks[m], 1.0, whole, nodes_);
            bound += value_at(c.error, j);
        } else {
            bound += value_at(c.error, j);
        }
    }
    if (bound + kinked_cells <= tolerance) return bound + kinked_cells;  // (Δ unmeasured: kink_terms measures it if phase 2 needs it)
    for (std::size_t m = 0; m < kinks.size(); ++m) {
        if (ramp[m] <= 0) continue;
        const double middle = slope_jump(j, kinks[m], widths[m], receiver, kMiddle);
        jumps[m] = middle * ramp[m] < 1e-2 * tolerance ? 2 * middle : std::max(middle, slope_jump(j, kinks[m], widths[m], receiver, kEnds));
        bound += jumps[m] * ramp[m];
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
    // shadow may fall between the points, and the rules agree on the unoccluded value however
    // much of A_j it hides. What it can hide lies within the occluders' penumbrae from the cell
    // (Receiver::penumbra_bound), whose factor adds to the cell's error. Where an occluder
    // reaches above a corner's level (no bound), the entry lies between 0 and the cell's value,
    // which becomes its error until splits find the shadow or leave it out of the shafts.
    auto unsampled_shadow = [&](EntryCell &e, bool shadowed) {
        if (shadowed || e.occluders.empty()) return;
        if (const std::optional<double> bound = receiver.penumbra_bound(e.region, ni, e.occluders, g_)) e.error += *bound;
        else e.error = std::max(e.error, e.fine);
    };
    // The other way round, light between every point: where none of a cell's points saw A_j
    // though occluders stand in its shaft, its rules agree on 0 however much of A_j some of its
    // points see (a slit between two slats). The entry then lies in [0, the factor to what the
    // occluders' umbrae leave of A_j] (Receiver::lit_bound), 0 where the cell sees none of it.
    auto unsampled_light = [&](EntryCell &e) {
        if (e.fine == 0 && e.error == 0 && !e.occluders.empty()) e.error = receiver.lit_bound(e.region, ni, e.occluders, g_);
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
    // The occluders' kinks add to a cell's error (kink_terms) where its shaft holds occluders (f_j
    // is the unoccluded factor elsewhere, smooth); a cell's error is at most its enclosing bound,
    // whatever the kinks' measured jumps say: a jump is measured at three points of its chord and
    // taken along all of it, and where the chord runs to the foot of the table leg whose edge
    // makes the kink, cells beside the leg counted up to 40 times their value (some with no
    // occluder in their shafts), and an office floor patch's entries ran out of regions at
    // estimates of 0.0128.
    auto kinks_and_enclosing = [&](EntryCell &e) {
        if (e.fine > 0 && !e.occluders.empty()) e.error += kink_terms(j, e.region, receiver);
        if (e.error > e.fine) e.error = std::min(e.error, enclosing_bound(j, e.region, e.fine, receiver));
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
        unsampled_light(e);
        on_contact(e);
        kinks_and_enclosing(e);
        return e;
    };

    std::vector<EntryCell> cells;
    RefinementTotals total;
    auto count = [&](EntryCell e) {
        total.value += e.fine, total.error += e.error;
        cells.push_back(std::move(e));
    };
    std::vector<Polygon3> parts;
    const std::span<const Plane> kinks = kinks_of(j);
    const bool afresh = (touch && !touch->cuts.empty()) || (kinked(j) && !front_part(patch_i_.polygon, plane, parts));
    if (afresh) {
        std::vector<Plane> cuts(row_cuts_);
        cuts.insert(cuts.end(), kinks.begin(), kinks.end());
        const std::vector<Region> roots = uncovered(front_pieces(patch_i_, plane, cuts, touch));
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
            unsampled_light(e);
            on_contact(e);
            kinks_and_enclosing(e);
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
    if (near_.empty() || !near_[j]) {
        s << ",\n  the first level's (each piece's 2 × 2 rule and its quarters')";
    } else {
        const auto split = std::count_if(second_at_.begin(), second_at_.end(), [&](const auto &at) { return std::binary_search(at.begin(), at.end(), j); });
        s << ",\n  the second level's (each piece's quarters' 2 × 2 rules and their quarters) over " << split << " of "
          << first_level_.size() << " pieces, the first level's over the others";
    }
    if (!row_cuts_.empty())
        s << "; patch i cut into " << pieces(patch_i_, row_cuts_).size() << " pieces along " << row_cuts_.size() << " planes of blockers standing on it";
    const auto alone = std::find_if(alone_.begin(), alone_.end(), [&](const Alone &a) { return a.j == j; });
    if (alone == alone_.end()) {
        if (std::find(kink_bounded_.begin(), kink_bounded_.end(), j) != kink_bounded_.end()) {
            if (kinked(j))
                s << ";\n  A_j's plane cuts patch i: each cell it cuts counts max(value, U - value) as its error, U the\n"
                     "  unoccluded factor from the cell's part in front of A_j (kink_bound)";
            if (!kinks_of(j).empty())
                s << ";\n  kinks (planes where occluders' edges line up with A_j's): " << kinks_of(j).size()
                  << "; the cells they cross count\n  what the kinks add to their error (kink_bound)";
        }
        return s.str();
    }
    s << ";\n  then refined alone (Receiver: the occluders in each region's shaft, clipped and subtracted),\n  ";
    if (alone->pieces == 0) s << "from the views' regions";
    else {
        s << "afresh over " << alone->pieces << " pieces of patch i (";
        const char *sep = "";
        if (const Contact *c = contact_of(j); c && !c->cuts.empty()) s << sep << "A_j touches part of an edge or chord of patch i", sep = "; ";
        if (kinked(j)) s << sep << "A_j's plane cuts patch i", sep = "; ";
        if (!kinks_of(j).empty()) s << sep << "kinks: " << kinks_of(j).size(), sep = "; ";
        s << ")";
    }
    s << ", " << alone->regions << " regions at the end; a region where no point saw A_j counts the factor to what\n"
         "  the occluders' umbrae leave of it as its error";
    if (alone->pieces == 0 && !kinks_of(j).empty())
        s << ";\n  kinks (planes where occluders' edges line up with A_j's): " << kinks_of(j).size() << "; they add to the errors of the cells they cross";
    return s.str();
}

}  // namespace lambert::formfactor::hemisphere
