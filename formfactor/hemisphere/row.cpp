// The `hemisphere` row: what the views hold and their two levels (see row.h); the entries
// refined alone are in row_alone.cpp.
#include "formfactor/hemisphere/row.h"

#include "core/interrupt.h"
#include "formfactor/analytic.h"
#include "formfactor/hemisphere/redistribution.h"
#include "formfactor/hemisphere/tolerances.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

namespace lambert::formfactor::hemisphere {

namespace {

/// A sphere about a region's corners' mean that holds them, and the region's diameter.
Sphere sphere_of(std::span<const Point3> corners) {
    Point3 c(0.0);
    for (const Point3 &p : corners) c += p / double(corners.size());
    double radius = 0, diameter = 0;
    for (std::size_t a = 0; a < corners.size(); ++a) {
        radius = std::max(radius, glm::length(corners[a] - c));
        for (std::size_t b = a + 1; b < corners.size(); ++b) diameter = std::max(diameter, glm::length(corners[a] - corners[b]));
    }
    return {c, radius, diameter};
}

// An entry's shadows are sharp (sharp_occluder) where their edges' penumbrae on patch i are
// narrower than this share of its size, twice the first level's point spacing: a narrower
// penumbra can fall between the first level's points, which then agree on a wrong value
// (docs/benchmarks.md has what a quarter and a half cost and caught on the office).
constexpr double kSharp = 0.5;
// Far clear entries (integrate_far): |Q3 − Q2| at most a hundredth of the tolerance and at most
// 1e-9. The far entries' errors are not redistributed (their rule's error is not the views'), so
// the absolute bound keeps the row sums exact to about 1e-9 whatever the tolerance.
constexpr double kFarShare = 1e-2, kFarAgreement = 1e-9;
// Kinks (kink_events) are looked for in the entries above this share of the tolerance: what a
// kink adds to an entry's error is a part of the value of the cells it crosses (on the louvres,
// at most 8 % of the entry), so below it the error stays far within the tolerance, and the
// search (a shaft per entry, its edges against A_j's) would cost a third of the fins' time.
constexpr double kKinkShare = 1e-3;
// The views the second level takes per piece: its quarters' quarters' 2 × 2 rules.
constexpr int kSecondViews = 64;

}  // namespace

RowIntegrator::RowIntegrator(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::pair<std::uint32_t, std::uint32_t> lumped)
    : mesh_(mesh), g_(g), i_(i),
      patch_i_{g.polygon(i), mesh.patches[i].normal, plane_of(mesh.patches[i]), g.diameter[i], kSceneEps * g.scene_diagonal},
      patch_sphere_{mesh.patches[i].centroid, g.radius[i], g.diameter[i]},
      candidates_of_(mesh, g, i), lumped_(lumped), value_(mesh.radiating_patches, 0.0), error_(mesh.radiating_patches, 0.0),
      state_(mesh.radiating_patches, EntryState::absent), acc_(mesh.radiating_patches, 0.0), in_rule_(mesh.radiating_patches, 0) {}

std::optional<std::vector<RowEntry>> RowIntegrator::integrate(double tolerance) {
    find_feet();
    const bool partial = choose_views(tolerance);
    // The lumped entry is the rest of what each point sees: only where the views hold every blocker.
    if (partial || lumped(i_)) lumped_ = {0, 0};
    find_row_cuts();
    find_afresh();
    if (!partial || viewed_ > 0) view_.emplace(mesh_, g_, i_, partial ? &include_ : nullptr, lumped_);
    return integrate_views(uncovered(pieces(patch_i_, row_cuts_)), tolerance);
}

std::vector<std::uint32_t> RowIntegrator::second_level_entries() const {
    std::vector<std::uint32_t> out;
    for (std::uint32_t j = 0; j < near_.size(); ++j)
        if (near_[j]) out.push_back(j);
    return out;
}

std::vector<std::uint32_t> RowIntegrator::far_entries() const {
    std::vector<std::uint32_t> out;
    for (const RowEntry &e : far_) out.push_back(e.j);
    return out;
}

Receiver RowIntegrator::receiver_of(std::uint32_t j) const { return Receiver(g_.polygon(j), mesh_.patches[j].normal, patch_i_.plane); }

// ---- What the views hold ----

/// Where at least half of the patches in front of i's plane can block (PatchGeometry::blocks),
/// the trees hold everything and give every entry: returns false. Otherwise each entry's shaft
/// from patch i is searched for blockers first (a shaft costs about as much as one tree spends
/// on ten entries). An entry whose shaft holds none has f_j(x) = F(x → A_j) at every x of patch
/// i, by the contour formula alone: it goes to clear_. The trees hold only the other entries
/// (in_views_) and the blockers in front of i's plane (include_). Returns true. Either way a view
/// gives every entry at its point, so its factors still sum to what the point sees in all.
bool RowIntegrator::choose_views(double tolerance) {
    const Plane &plane_i = patch_i_.plane;
    const double lift = kLift * g_.scene_diagonal;
    std::size_t sources = 0, blockers = 0;
    include_.assign(mesh_.patches.size(), 0);
    for (std::uint32_t k = 0; k < mesh_.patches.size(); ++k) {
        if (k == i_) continue;
        const auto c = g_.polygon(k);
        if (std::none_of(c.begin(), c.end(), [&](const Point3 &p) { return plane_i.side(p) > lift; })) continue;
        ++sources;
        if (g_.blocks[k]) ++blockers, include_[k] = 1;
    }
    if (2 * blockers >= sources) return false;
    in_views_.assign(mesh_.radiating_patches, 0);
    clearance_.assign(mesh_.radiating_patches, Clearance::blocked);
    sharp_.assign(mesh_.radiating_patches, 0);
    for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j) {
        if (j == i_ || !faces_each_other(mesh_, g_, i_, j)) continue;
        const Receiver receiver = receiver_of(j);
        if (receiver.empty()) continue;
        if (blockers > 0) {
            const std::optional<std::uint32_t> k = sharpest_occluder(j, receiver);
            if (k) {
                include_[j] = in_views_[j] = 1, ++viewed_;
                sharp_[j] = sharp_occluder(j, *k);
                continue;
            }
        }
        const auto front = receiver.polygon();
        if (front.size() > 5) throw std::logic_error("hemisphere: a patch's front part has more than 5 corners");
        Clear c{j, static_cast<int>(front.size()), {}, plane_j(j)};
        std::copy(front.begin(), front.end(), c.polygon.begin());
        if (integrate_far(c, tolerance)) {
            clearance_[j] = Clearance::far;
            continue;
        }
        clear_.push_back(c);
        clearance_[j] = Clearance::clear;
    }
    return true;
}

double RowIntegrator::separation(std::uint32_t a, std::uint32_t b) const {
    return glm::length(mesh_.patches[a].centroid - mesh_.patches[b].centroid) - g_.radius[a] - g_.radius[b];
}

/// Whether occluder k, if it lies in entry j's shaft, lies so near patch i, compared with A_j,
/// that the edge of its shadow on patch i (as A_j's points cast it) is sharp at the scale of
/// patch i (kSharp): that edge's penumbra is about diam(A_j) · a / b wide (a, b: the occluder's
/// distances from patch i and from A_j), here bounded from below with a ≥ the spheres'
/// separation and b ≤ the centroids' distance and both radii. An entry's shadows are sharp
/// where one of its occluders is. `of_i`: patch i's sphere, or one of its pieces' (the piece's
/// size the scale).
bool RowIntegrator::sharp_occluder(std::uint32_t j, std::uint32_t k, const Sphere &of_i, double a) const {
    const double dj = g_.diameter[j], limit = kSharp * of_i.diameter;
    const Point3 &ck = mesh_.patches[k].centroid;
    const double rk = g_.radius[k];
    a = std::max(0.0, a);
    const double b = glm::length(ck - mesh_.patches[j].centroid) + rk + g_.radius[j];
    return dj * a < limit * b;
}

/// A clear entry at least patch i's size away from it, whose plane does not cut it: f_j is
/// smooth over patch i, and its 3 × 3 Gauss rule is taken, with |Q3 − Q2| as the error, where
/// that is small enough (kFarShare, kFarAgreement; far_). Its 13 points replace the views' 80.
/// The views' row sum then lacks Σ_far f_j at each point, a smooth function that their rule
/// integrates as closely as these rules do, so the second phase's correction still holds and
/// the row's sum moves by at most the far entries' errors.
bool RowIntegrator::integrate_far(const Clear &c, double tolerance) {
    const std::uint32_t j = c.j;
    if (cuts_patch_i(j) || !feet_.empty()) return false;  // (its rule runs over all of patch i, feet included)
    if (!(separation(j) >= g_.diameter[i_])) return false;
    double q[2] = {0, 0};
    for (int order : {2, 3}) {
        quadrature::patch_rule(patch_i_.polygon, order, nodes_);
        for (const quadrature::Node &node : nodes_) q[order - 2] += node.w * analytic::contour_sum(node.x, patch_i_.normal, c.corners());
    }
    const double error = std::abs(q[1] - q[0]);
    if (error > std::min(kFarShare * tolerance, kFarAgreement)) return false;
    far_.push_back({j, q[1], error});
    return true;
}

/// Whether one convex solid (PatchGeometry::shell_planes) among the blockers in entry j's shaft
/// hides all of A_j's part in front of patch i from all of patch i: F_ij = 0 exactly. S's shadow
/// from a point (the points whose segments to it cross S's surface) is convex: where the
/// segments from p to two points cross it, the segment from p to a point between them crosses
/// the segment joining those crossings, inside S. So S hides all of A_j from a point where it
/// hides A_j's corners, and the points from which it hides all of A_j (the intersection of the
/// shadows of A_j's points) form a convex set, which holds patch i where it holds patch i's
/// corners: every segment from a corner of patch i to a corner of A_j must cross S's surface. A
/// segment does where it passes through S taken kSceneEps of the scene's size smaller (so that
/// grazing S does not count) and one of its ends lies outside S (a segment inside a room, the
/// solid its walls bound, crosses nothing).
bool RowIntegrator::hidden_by_one_shell(std::uint32_t j) {
    const Receiver receiver = receiver_of(j);
    if (receiver.empty()) return true;
    candidates_of_.of(j, receiver, candidates_);
    return hidden_by_one_shell(receiver, candidates_);
}

bool RowIntegrator::hidden_by_one_shell(const Receiver &receiver, std::span<const std::uint32_t> candidates) const {
    const double eps = patch_i_.scene_eps;
    auto crosses = [&](const std::vector<Plane> &solid, const Point3 &a, const Point3 &b) {
        auto outside = [&](const Point3 &p) { return std::any_of(solid.begin(), solid.end(), [&](const Plane &h) { return h.side(p) > eps; }); };
        if (!outside(a) && !outside(b)) return false;
        double t0 = 0, t1 = 1;
        for (const Plane &h : solid) {
            const double sa = h.side(a) + eps, sb = h.side(b) + eps;  // ≤ 0 inside the smaller solid
            if (sa > 0 && sb > 0) return false;
            if (sa > 0) t0 = std::max(t0, sa / (sa - sb));
            else if (sb > 0) t1 = std::min(t1, sa / (sa - sb));
        }
        return t0 < t1;
    };
    int tried = -1;
    for (std::uint32_t k : candidates) {
        const int s = g_.shell[k];
        if (s < 0 || s == tried || g_.shell_planes[s].empty()) continue;
        tried = s;  // a shell's patches come one after another more often than not
        const std::vector<Plane> &solid = g_.shell_planes[s];
        bool all = true;
        for (const Point3 &a : patch_i_.polygon)
            for (const Point3 &b : receiver.polygon())
                if (all && !crosses(solid, a, b)) all = false;
        if (all) return true;
    }
    return false;
}

/// Whether all of A_j's part in front of patch i is hidden from all of patch i: by one convex
/// solid (hidden_by_one_shell), or by the blockers in its shaft one by one, nothing being left of
/// it outside their umbrae from patch i's corners (Receiver::lit_part). F_ij = 0 exactly.
bool RowIntegrator::hidden_from_patch_i(std::uint32_t j) {
    Receiver receiver = receiver_of(j);
    if (receiver.empty()) return true;
    candidates_of_.of(j, receiver, candidates_);
    return hidden_by_one_shell(receiver, candidates_) || !receiver.lit_part(patch_i_.polygon, candidates_, g_);
}

/// Whether entry j takes the views' second level over every piece whatever its estimate: it
/// touches an edge of patch i or its plane cuts patch i (phase 2 starts from its cells), or it is
/// the lumped entry (whose shaft is the enclosure's; the views hold everything where there is
/// one). An entry nearer than a piece's size, or with shadows sharp at its scale, takes it over
/// that piece (second_pieces).
bool RowIntegrator::second_everywhere(std::uint32_t j) const { return lumped(j) || contact_of(j) || kinked(j); }

/// Whether entry j is near patch i (less than its size away) or has sharp shadows on it
/// (sharp()): then also near one of its pieces or sharp at its scale, or neither.
bool RowIntegrator::near_or_sharp(std::uint32_t j) { return separation(j) < g_.diameter[i_] || sharp(j); }

/// The pieces of patch i (their positions in first_level_) over which entry j, near patch i or
/// with sharp shadows on it, takes the second level: those less than their own size away from
/// A_j (f_j is near-singular at their first level's scale), and those on which an occluder in
/// j's shaft casts shadows sharp at their scale (sharp_occluder with the piece for patch i). A
/// strip's pieces are near squares of its width: judged at the strip's length, every entry a few
/// widths away took the second level over all of them. One piece is the patch itself (a foot
/// may have taken the rest: judged at the patch's scale, which is the safer side).
void RowIntegrator::second_pieces(std::uint32_t j, std::vector<std::uint32_t> &out) {
    out.clear();
    if (first_level_.size() == 1) {
        out.push_back(0);
        return;
    }
    const bool sharp_at_patch = sharp(j);
    if (sharp_at_patch) {
        const Receiver receiver = receiver_of(j);
        candidates_of_.of(j, receiver, candidates_);
    }
    auto distance = [&](const Sphere &s, std::uint32_t k) {  // a lower bound, from the piece to patch k
        return point_polygon_distance(s.centre, g_.polygon(k), mesh_.patches[k].normal) - s.radius;
    };
    for (std::uint32_t p = 0; p < first_level_.size(); ++p) {
        const Sphere &s = piece_spheres_[p];
        bool take = distance(s, j) < s.diameter;
        if (!take && sharp_at_patch)
            take = std::any_of(candidates_.begin(), candidates_.end(), [&](std::uint32_t k) { return sharp_occluder(j, k, s, distance(s, k)); });
        if (take) out.push_back(p);
    }
}

/// An occluder in entry j's shaft, one that casts sharp shadows where there is one, or none.
std::optional<std::uint32_t> RowIntegrator::sharpest_occluder(std::uint32_t j, const Receiver &receiver) {
    return candidates_of_.find(j, receiver, [&](std::uint32_t k) { return sharp_occluder(j, k); });
}

/// Whether one of entry j's occluders casts sharp shadows (sharp_occluder): kept from
/// choose_views, or found here in a row whose views hold everything (choose_views looked at no
/// shafts), once per entry.
bool RowIntegrator::sharp(std::uint32_t j) {
    if (sharp_.empty()) sharp_.assign(mesh_.radiating_patches, kUnknown);
    if (sharp_[j] == kUnknown) {
        const Receiver receiver = receiver_of(j);
        std::optional<std::uint32_t> k;
        if (!receiver.empty()) k = sharpest_occluder(j, receiver);
        sharp_[j] = k && sharp_occluder(j, *k);
    }
    return sharp_[j] != 0;
}

// ---- The entries' geometry ----

/// Whether A_j's plane cuts patch i (corners more than a relative kRelEps on both sides).
bool RowIntegrator::cuts_patch_i(std::uint32_t j) const { return cuts(plane_j(j), patch_i_.polygon, patch_i_.rel_eps()); }

/// row_cuts_: the planes of the blockers that stand on patch i, each once. What such a blocker
/// hides from a point of patch i changes at once where the point crosses its plane (a box
/// resting on a floor patch hides all of A_j from the points under it, and maybe little from
/// those just beside it).
void RowIntegrator::find_row_cuts() {
    row_cuts_.clear();
    for (std::uint32_t k = 0; k < mesh_.patches.size(); ++k) {
        if (k == i_ || !g_.blocks[k]) continue;
        const Plane plane = plane_j(k);
        if (stands_on(patch_i_, g_.polygon(k), mesh_.patches[k].normal, plane) && !on_cut(patch_i_, *chord(patch_i_, plane), row_cuts_))
            row_cuts_.push_back(plane);
    }
    // The feet's edges too (a foot whose solid's sides do not stand on patch i: a patch on a
    // capped shell's cap lying on it), so that every piece lies wholly under a foot or beside it.
    for (const std::vector<Plane> &sides : feet_)
        for (const Plane &h : sides)
            if (const std::optional<Chord> c = chord(patch_i_, h); c && !on_cut(patch_i_, *c, row_cuts_)) row_cuts_.push_back(h);
}

/// feet_: the patches resting on patch i (rests_on: a solid's bottom face on the floor) that close
/// a solid (PatchGeometry::closes_solid; a lone panel back to back with patch i is none, and i's
/// front sees past it). Points under one touch the solid: whatever lies above them (its inside,
/// a table top that meets its top in its plane) they do not see.
void RowIntegrator::find_feet() {
    feet_.clear();
    for (std::uint32_t k = 0; k < mesh_.patches.size(); ++k)
        if (k != i_ && g_.closes_solid[k] && rests_on(patch_i_, g_.polygon(k), mesh_.patches[k].normal))
            feet_.push_back(foot_sides(g_.polygon(k), mesh_.patches[k].normal));
}

std::vector<Region> RowIntegrator::uncovered(std::vector<Region> regions) const {
    drop_under_feet(regions, feet_, patch_i_.scene_eps);
    return regions;
}

/// afresh_[j]: the views' rules cannot resolve f_j, however they agree, and entry j is
/// integrated afresh over pieces of patch i of its own (front_pieces): A_j touches an edge or
/// chord of patch i along only part of it (Contact::cuts: non-conforming meshes, a wall patch on
/// a floor patch's edge, offset; a cabinet face's patch standing on a floor patch), where f_j is
/// singular at the contact's ends too, and where such an end lies inside the edge no cell's
/// rules see it: their estimates can be 6× short. The cuts make those ends corners of the pieces
/// (as at a shared edge's ends, where the rules converge). The contacts found on the way are
/// kept for refine_entry (contact_of).
void RowIntegrator::find_afresh() {
    afresh_.assign(mesh_.radiating_patches, 0);
    contacts_.clear();
    for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j) {
        if (j == i_ || lumped(j) || !faces_each_other(mesh_, g_, i_, j)) continue;  // (an enclosure touches nothing)
        std::optional<Contact> touch = contact(patch_i_, g_.polygon(j), plane_j(j));
        if (!touch) continue;
        afresh_[j] = !touch->cuts.empty();
        contacts_.emplace_back(j, std::move(*touch));
    }
}

/// Entry j's contact with an edge of patch i, or null (find_afresh).
const Contact *RowIntegrator::contact_of(std::uint32_t j) const {
    const auto it = std::lower_bound(contacts_.begin(), contacts_.end(), j, [](const auto &e, std::uint32_t k) { return e.first < k; });
    return it != contacts_.end() && it->first == j ? &it->second : nullptr;
}

bool RowIntegrator::find_kinks(std::uint32_t j) {
    const Receiver receiver = receiver_of(j);
    if (receiver.empty() || clear(j)) return false;
    candidates_of_.of(j, receiver, candidates_);
    if (candidates_.empty()) return false;
    const double eps = patch_i_.rel_eps();
    auto side_of_patch = [&](const Plane &h) {  // +1 or −1 where every corner lies strictly on that side, else 0
        int sign = 0;
        for (const Point3 &p : patch_i_.polygon) {
            const double d = h.side(p);
            const int s = d > eps ? 1 : d < -eps ? -1 : 0;
            if (s == 0 || (sign != 0 && s != sign)) return 0;
            sign = s;
        }
        return sign;
    };
    auto before = [](const Point3 &p, const Point3 &q) { return std::tie(p.x, p.y, p.z) < std::tie(q.x, q.y, q.z); };
    // The occluders' edges, each with its ends in lexicographic order (the key that pairs the two
    // faces sharing it) and its face's side_of_patch: a patch's, or the face's it belongs to.
    struct Edge {
        Segment s;
        Point3 lo, hi;
        int side;
    };
    std::vector<Edge> edges;
    std::vector<Face> faces;
    std::vector<int> seen_faces;
    for (std::uint32_t k : candidates_) {
        const int f = g_.face[k];
        if (f >= 0 && std::find(seen_faces.begin(), seen_faces.end(), f) != seen_faces.end()) continue;
        if (f >= 0) seen_faces.push_back(f);
        const std::span<const Point3> c = f >= 0 ? std::span<const Point3>(g_.face_polygon[f]) : g_.polygon(k);
        const int side = side_of_patch(plane_j(k));
        for (std::size_t a = 0, b = c.size() - 1; a < c.size(); b = a++) {
            const auto [lo, hi] = std::minmax(c[b], c[a], before);
            edges.push_back({{c[b], c[a]}, lo, hi, side});
        }
        faces.push_back({plane_j(k), c});
    }
    // An edge that two faces share is on the outline of what they hide only from points in front
    // of exactly one of them (their planes oriented alike about it: the edge run the opposite
    // ways). Where every corner of patch i lies strictly on one side of both, and the same side,
    // it is on no outline seen from patch i: no event. (Panels block from either side: the
    // test is geometric, not about which side faces x.)
    std::stable_sort(edges.begin(), edges.end(), [&](const Edge &a, const Edge &b) { return a.lo != b.lo ? before(a.lo, b.lo) : before(a.hi, b.hi); });
    std::vector<Segment> outline;
    for (std::size_t k = 0; k < edges.size();) {
        std::size_t end = k + 1;
        while (end < edges.size() && edges[end].lo == edges[k].lo && edges[end].hi == edges[k].hi) ++end;
        bool hidden = false;
        if (end - k == 2) {
            const Edge &e = edges[k], &other = edges[k + 1];
            const int sb = e.s.a == other.s.b ? other.side : -other.side;  // the other's plane oriented as e's about the edge
            hidden = e.side != 0 && e.side == sb;
        }
        if (!hidden) outline.push_back(edges[k].s);
        k = end;
    }
    std::vector<Plane> planes;
    std::vector<double> widths;
    kink_events(patch_i_, receiver.polygon(), outline, faces, row_cuts_, planes, &widths);
    if (planes.empty()) return false;
    const std::size_t n = planes.size();
    kinks_.push_back({j, std::move(planes), std::vector<double>(n, -1.0), std::move(widths)});
    return true;
}

const RowIntegrator::Kinks *RowIntegrator::kinks_entry(std::uint32_t j) const {
    const auto it = std::lower_bound(kinks_.begin(), kinks_.end(), j, [](const Kinks &e, std::uint32_t k) { return e.j < k; });
    return it != kinks_.end() && it->j == j ? &*it : nullptr;
}

std::span<const Plane> RowIntegrator::kinks_of(std::uint32_t j) const {
    const Kinks *k = kinks_entry(j);
    return k ? std::span<const Plane>(k->planes) : std::span<const Plane>();
}

std::span<double> RowIntegrator::jumps_of(std::uint32_t j) {
    Kinks *k = const_cast<Kinks *>(kinks_entry(j));  // the entry is this integrator's own
    return k ? std::span<double>(k->jumps) : std::span<double>();
}

std::span<const double> RowIntegrator::widths_of(std::uint32_t j) const {
    const Kinks *k = kinks_entry(j);
    return k ? std::span<const double>(k->widths) : std::span<const double>();
}

// ---- The views' levels ----

/// The region's 2 × 2 Gauss rule, Σ_k w_k f(x_k) · fraction, over the entries of a level of the
/// views: all of them (false), or only those of the second (true: near_view_).
SparseRow RowIntegrator::rule(const Region &r, bool second) {
    quadrature::patch_rule(r.corners.span(), 2, nodes_);
    touched_.clear();
    const Normal3 &ni = patch_i_.normal;
    View *view = second && !second_in_view_ ? (near_view_ ? &*near_view_ : nullptr) : (view_ ? &*view_ : nullptr);
    // The views give only their entries (not the clear ones, which they may hold as blockers of
    // others): the second level's, or all those of in_views_.
    const std::vector<std::uint8_t> *wanted = second ? &second_wanted_ : in_views_.empty() ? nullptr : &in_views_;
    auto accumulate = [&](std::uint32_t j, double value) {
        if (!in_rule_[j]) in_rule_[j] = 1, touched_.push_back(j);
        acc_[j] += value;
    };
    for (const quadrature::Node &node : nodes_) {
        if (view) {
            view->view(node.x, seen_, wanted);
            for (const auto &[j, f] : seen_) accumulate(j, node.w * r.fraction * f);
        }
        for (const Clear &c : clear_) {  // what x sees of A_j: its part in front of i's plane, from the front
            if (second && !second_here_[c.j]) continue;
            const double f = c.plane.side(node.x) > 0 ? analytic::contour_sum(node.x, ni, c.corners()) : 0.0;
            accumulate(c.j, node.w * r.fraction * f);
        }
    }
    std::sort(touched_.begin(), touched_.end());
    SparseRow out;
    out.reserve(touched_.size());
    for (std::uint32_t j : touched_) out.push_back({j, acc_[j]}), acc_[j] = 0, in_rule_[j] = 0;
    return out;
}

RowIntegrator::Cell RowIntegrator::make_cell(const Region &r, const SparseRow &coarse, bool second) {
    Cell c{r, {}, {}, {}};
    const std::array<Region, 4> children = split(r);
    for (int k = 0; k < 4; ++k) c.child_rules[k] = rule(children[k], second);
    const std::array<const SparseRow *, 4> parts{&c.child_rules[0], &c.child_rules[1], &c.child_rules[2], &c.child_rules[3]};
    add_rows(parts, c.fine);
    for_each_difference(c.fine, coarse, [&](std::uint32_t j, double d) { c.error.push_back({j, std::abs(d)}); });
    return c;
}

/// Adds the level's cells' values and estimates of the entries `wanted` to value_ and error_.
template <class Wanted>
void RowIntegrator::add_level(const std::vector<std::size_t> &level, Wanted &&wanted) {
    for (std::size_t k : level) {
        for (const auto &[j, f] : cells_[k].fine)
            if (wanted(j)) value_[j] += f;
        for (const auto &[j, e] : cells_[k].error) {
            if (!wanted(j)) continue;
            error_[j] += e;
            enter(j);
        }
    }
}

/// Phase 1 (views) in two levels, over the row's pieces of patch i. The first gives every
/// entry: each piece's 2 × 2 rule and its quarters' (20 views of everything the views hold),
/// the quarters' sum the value and its difference from the piece's rule the error estimate. The
/// second splits every piece for the entries that need it (choose_second_level). Phase 2: every
/// entry still over the tolerance is refined alone (refine_and_redistribute).
std::optional<std::vector<RowEntry>> RowIntegrator::integrate_views(const std::vector<Region> &roots, double tolerance) {
    for (const Region &root : roots) {
        check_interrupt();
        cells_.push_back(make_cell(root, rule(root, false), false));
        first_level_.push_back(cells_.size() - 1);
        piece_spheres_.push_back(sphere_of(root.corners.span()));
    }
    add_level(first_level_, [](std::uint32_t) { return true; });
    add_unseen_entries();
    std::sort(entries_.begin(), entries_.end());
    choose_second_level(tolerance);
    integrate_second_level();
    bound_singular_entries(tolerance);
    std::sort(entries_.begin(), entries_.end());
    // Shadows between every point: an entry whose views saw no shadow in some cell, though
    // occluders stand in the cell's shaft, may be too large by up to that cell's value (the
    // entries at most the tolerance cannot be off by more). The first level's were counted in
    // choose_second_level. (Not the lumped entry: its shaft is the whole room's, so the guard
    // would take its whole value. Where the points miss a shadow on it they miss the entry that
    // casts it, which then counts too little by as much: the open case of shadows between every
    // point.)
    for (std::uint32_t j : entries_)
        if (near_[j] && !lumped(j) && value_[j] > tolerance && error_[j] <= tolerance)
            error_[j] = std::max(error_[j], unsampled_shadows(j, cells_of(j)));
    if (!refine_and_redistribute(tolerance)) return std::nullopt;
    return assemble_row();
}

/// The entries that take the second level whatever their estimates, also where no point saw
/// them: the light can fall between every point as shadows can (floor patches under a desk's
/// edge see ceiling patches through a strip along it that no point of the first level saw).
/// Where the views hold everything (most of what patch i faces can block), every entry that no
/// point saw goes to unseen_, for the second level in the first level's trees, which hold its
/// blockers (add_unseen_to_second_level; docs/benchmarks.md has the cube grid's entries that
/// the first level missed). Elsewhere those that need it anyway do (second_everywhere,
/// near_or_sharp), but not those that one convex solid hides from all of patch i: 0.
void RowIntegrator::add_unseen_entries() {
    unseen_.clear();
    for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j) {
        if (state_[j] != EntryState::absent || afresh_[j]) continue;
        if (!in_views_.empty()) {
            if (in_views_[j] && (second_everywhere(j) || near_or_sharp(j)) && !hidden_by_one_shell(j)) enter(j);
        } else if (j != i_ && !lumped(j) && faces_each_other(mesh_, g_, i_, j)) {
            unseen_.push_back(j);  // entered by choose_second_level, unless hidden_from_patch_i
        }
    }
    if (lumped_.first < lumped_.second) enter(lumped_.first);
}

/// near_: the second level's entries, and second_at_: the pieces where each takes it. Over every
/// piece: those whose estimates exceed the tolerance, those that phase 2 starts from their cells
/// whatever their estimates (second_everywhere), and those no point of the first level saw
/// (unseen_). Over some pieces: those near them or with shadows sharp at their scale
/// (second_pieces). Shadows between every point count in the first level's estimates
/// (unsampled_shadows), so that an entry whose 20 points per piece all miss a shadow in its
/// shaft goes on (over every piece). Then the views that give them. Where the views
/// hold everything, the second level is taken in their trees (view_), which hold every
/// blocker; the views give only its entries (the others' patches still hide what they hide, but
/// are not summed, and in an open block of buildings they were most of a view's cost). Elsewhere
/// in trees that hold only those entries and the blockers in their shafts (near_view_), or,
/// where those would hold most of what the first level's hold (a grid of cubes, where most
/// entries have sharp shadows), every entry takes the second level in the first level's trees:
/// a tree costs about the same for any entries it gives.
void RowIntegrator::choose_second_level(double tolerance) {
    near_.assign(mesh_.radiating_patches, 0);
    second_in_view_ = in_views_.empty();
    std::vector<std::uint8_t> hold(mesh_.patches.size(), 0);  // what the second level's views hold
    std::size_t held = 0;
    const std::size_t n = first_level_.size();
    second_at_.assign(n, {});
    std::vector<std::uint32_t> some;
    auto everywhere = [&](std::uint32_t j) {
        for (std::vector<std::uint32_t> &at : second_at_) at.push_back(j);
    };
    for (std::uint32_t j : entries_) {
        if (afresh_[j]) continue;  // integrated afresh over pieces of its own: the views' values are not used
        some.clear();
        if (!second_everywhere(j) && error_[j] <= tolerance) {
            if (near_or_sharp(j)) second_pieces(j, some);
            if (some.empty()) {
                if (value_[j] > tolerance) error_[j] = std::max(error_[j], unsampled_shadows(j, first_level_));
                if (error_[j] <= tolerance) continue;
            }
        }
        if (some.empty()) everywhere(j);
        else
            for (std::uint32_t p : some) second_at_[p].push_back(j);
        near_[j] = 1;
        if (second_in_view_ || clear(j)) continue;  // clear: by the contour formula at each point (rule)
        if (!hold[j]) hold[j] = 1, ++held;
        const Receiver receiver = receiver_of(j);
        if (receiver.empty()) continue;
        candidates_of_.of(j, receiver, candidates_);
        for (std::uint32_t k : candidates_)
            if (!hold[k]) hold[k] = 1, ++held;
    }
    add_unseen_to_second_level(everywhere);
    if (std::all_of(second_at_.begin(), second_at_.end(), [](const auto &at) { return at.empty(); })) return second_at_.clear();
    if (!second_in_view_ && view_ && 2 * held > view_->size()) {
        second_in_view_ = true;
        for (std::vector<std::uint32_t> &at : second_at_) at.clear();
        for (std::uint32_t j : entries_)
            if (!afresh_[j]) near_[j] = 1, everywhere(j);
    } else if (!second_in_view_ && held > 0) {
        near_view_.emplace(mesh_, g_, i_, &hold);
    }
}

/// The entries that no point of the first level saw, where the views hold everything (unseen_),
/// take the second level over every piece, unless they are hidden from all of patch i
/// (hidden_from_patch_i: not in the row). A proof costs about a view (the entry's shaft and the
/// umbrae), the second level kSecondViews views per piece that no other entry splits: the proofs
/// are tried where those would cost more, until one fails (then every piece is split anyway).
/// A louvre slat's edge strip (50 pieces) faces 144 patches of the other slats that no point
/// sees, and the umbrae of the slats between hide every one.
template <class Everywhere>
void RowIntegrator::add_unseen_to_second_level(Everywhere &&everywhere) {
    if (unseen_.empty()) return;
    const auto unsplit = std::count_if(second_at_.begin(), second_at_.end(), [](const auto &at) { return at.empty(); });
    bool prove = static_cast<std::size_t>(kSecondViews * unsplit) > unseen_.size();
    std::size_t kept = 0;
    for (std::uint32_t j : unseen_) {
        if (prove && hidden_from_patch_i(j)) continue;
        prove = false;
        enter(j);
        near_[j] = 1, everywhere(j);
        unseen_[kept++] = j;
    }
    unseen_.resize(kept);
    if (kept == 0) return;
    std::sort(entries_.begin(), entries_.end());
    for (std::vector<std::uint32_t> &at : second_at_) std::sort(at.begin(), at.end());
}

/// The second level: the quarters of each piece that some entry takes it over, as cells of
/// their own, over those entries (second_at_), whose values and estimates there they replace.
/// The first level's row sum is the exact one where its points' factors sum to a constant (1 in
/// a closed enclosure): the second level's change goes into correction_, back onto the other
/// entries with phase 2's.
void RowIntegrator::integrate_second_level() {
    if (second_at_.empty()) return;  // no entry takes it
    quarters_.assign(first_level_.size(), kNoQuarters);
    second_here_.assign(mesh_.radiating_patches, 0);
    second_wanted_.assign(mesh_.radiating_patches, 0);
    for (std::size_t p = 0; p < first_level_.size(); ++p) {
        const std::vector<std::uint32_t> &at = second_at_[p];
        if (at.empty()) continue;
        check_interrupt();
        for (std::uint32_t j : at) second_here_[j] = 1, second_wanted_[j] = in_views_.empty() || in_views_[j];
        const std::array<Region, 4> quarters = split(cells_[first_level_[p]].region);
        quarters_[p] = cells_.size();
        for (int k = 0; k < 4; ++k) {
            SparseRow coarse;  // the quarter's first-level rule, over the second level's entries
            for (const auto &e : cells_[first_level_[p]].child_rules[k])
                if (second_here_[e.first]) coarse.push_back(e);
            cells_.push_back(make_cell(quarters[k], coarse, true));
            second_level_.push_back(cells_.size() - 1);
        }
        for (std::uint32_t j : at) second_here_[j] = second_wanted_[j] = 0;
    }
    for (std::uint32_t j : entries_) {
        if (!near_[j]) continue;
        correction_ -= value_[j];
        value_[j] = error_[j] = 0;
        for (std::size_t k : cells_of(j)) value_[j] += value_at(cells_[k].fine, j), error_[j] += value_at(cells_[k].error, j);
        correction_ += value_[j];
    }
}

/// Entry j's cells: over each piece, its quarters where j takes the second level there, else the
/// piece's first-level cell.
std::vector<std::size_t> RowIntegrator::cells_of(std::uint32_t j) const {
    if (!near_[j]) return first_level_;
    std::vector<std::size_t> out;
    for (std::size_t p = 0; p < first_level_.size(); ++p) {
        const std::vector<std::uint32_t> &at = second_at_[p];
        if (quarters_[p] != kNoQuarters && std::binary_search(at.begin(), at.end(), j))
            for (std::size_t k = 0; k < 4; ++k) out.push_back(quarters_[p] + k);
        else
            out.push_back(first_level_[p]);
    }
    return out;
}

/// The entries that the views' rules cannot resolve (find_afresh) are refined alone whatever
/// their estimates: E ≥ 1 until then (every entry lies in [0, 1]). So is an entry that touches
/// an edge of patch i (its cells on the contact are split small: see refine_entry). One whose
/// plane cuts patch i elsewhere than along the row's cuts (kinked): f_j is 0 behind the plane
/// and, in front, falls to 0 at it like the distance. Where a cell's points all lie in front,
/// the rules integrate the front's smooth continuation over the whole cell, negative behind,
/// and agree on it, and a thin strip in front can hold no point at all. The cells the plane
/// cuts count their bound instead of their estimates (kink_bound); where the sum exceeds the
/// tolerance, the entry is integrated afresh over the front part (refine_entry), where f_j is
/// smooth. Refining every kinked entry alone, whatever its bound, would spend most of phase 2
/// on entries far below the tolerance.
void RowIntegrator::bound_singular_entries(double tolerance) {
    for (std::uint32_t j = 0; j < mesh_.radiating_patches; ++j) {
        if (j == i_ || lumped(j) || !faces_each_other(mesh_, g_, i_, j) || far(j)) continue;  // (an enclosure touches nothing)
        const bool kinks = !afresh_[j] && !contact_of(j) && state_[j] != EntryState::absent && value_[j] > kKinkShare * tolerance && find_kinks(j);
        if (!afresh_[j] && !contact_of(j) && !kinked(j) && !kinks) continue;
        if (!afresh_[j] && !contact_of(j) && state_[j] != EntryState::absent) {  // kinked alone, and in the views' cells: bounded there
            error_[j] = kink_bound(j, cells_of(j), tolerance);
            kink_bounded_.push_back(j);
            continue;
        }
        enter(j);
        error_[j] = std::max(error_[j], 1.0);
    }
}

/// Phase 2: every entry whose estimate, with what the correction would give it, exceeds the
/// tolerance is refined alone, its change added to the correction, until none is; then, in an
/// enclosed scene (PatchGeometry::enclosed), the correction goes onto the others
/// (redistribution.h). False where the lumped entry would need
/// refining (it cannot be: hemisphere_row goes without lumping).
bool RowIntegrator::refine_and_redistribute(double tolerance) {
    refined_ = 0;
    // The lumped entry stands for the enclosure's patches that face patch i: its target is
    // their tolerances summed, what those entries one by one would promise of their sum.
    double lumped_tolerance = 0;
    for (std::uint32_t j = lumped_.first; j < lumped_.second; ++j)
        if (faces_each_other(mesh_, g_, i_, j)) lumped_tolerance += tolerance;
    std::vector<std::pair<double, double>> others;
    for (;;) {
        others.clear();
        for (std::uint32_t j : entries_)
            if (state_[j] != EntryState::refined_alone) others.push_back({value_[j], error_[j]});
        // Only where the points' factors sum to a constant: in an enclosed scene. Elsewhere what
        // the points miss (a sky, the backs of obstruction-only patches) varies over patch i, the
        // first level's row sum is not exact, and the entries keep their own values.
        const Redistribution shares = redistribute(g_.enclosed ? correction_ : 0.0, others);
        bool more = false;
        for (std::uint32_t j : entries_)
            if (state_[j] != EntryState::refined_alone &&
                error_[j] + std::abs(shares.share(value_[j], error_[j])) > (lumped(j) ? lumped_tolerance : tolerance)) {
                if (lumped(j)) return false;
                check_interrupt();
                const double before = value_[j];
                refine_entry(j, cells_of(j), tolerance, value_[j], error_[j]);
                correction_ += value_[j] - before;
                state_[j] = EntryState::refined_alone, ++refined_, more = true;
            }
        if (more) continue;
        for (std::uint32_t j : entries_)
            if (state_[j] != EntryState::refined_alone) {
                const double s = shares.share(value_[j], error_[j]);
                value_[j] -= s, error_[j] += std::abs(s);
            }
        return true;
    }
}

/// The row from value_ and error_, with the far entries merged in (both increase in j).
std::vector<RowEntry> RowIntegrator::assemble_row() {
    std::vector<RowEntry> row;
    row.reserve(entries_.size() + far_.size());
    auto far_entry = far_.begin();
    for (std::uint32_t j : entries_) {
        for (; far_entry != far_.end() && far_entry->j < j; ++far_entry) row.push_back(*far_entry);
        if (value_[j] != 0 || error_[j] != 0) row.push_back({j, value_[j], error_[j]});  // (no point saw it at any level: none)
        error_[j] = 0, state_[j] = EntryState::absent;
    }
    row.insert(row.end(), far_entry, far_.end());
    regions_ = 0;
    for (std::size_t p = 0; p < first_level_.size(); ++p) regions_ += quarters_.empty() || quarters_[p] == kNoQuarters ? 1 : 4;
    return row;
}

}  // namespace lambert::formfactor::hemisphere

namespace lambert::formfactor {

std::vector<RowEntry> hemisphere_row(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const Options &options, RowDebug *debug,
                                     std::pair<std::uint32_t, std::uint32_t> lumped) {
    std::optional<hemisphere::RowIntegrator> integrator;
    integrator.emplace(mesh, g, i, lumped);
    std::optional<std::vector<RowEntry>> row = integrator->integrate(tolerance_of(options));
    if (!row) {  // the lumped entry needs more than the views: the row again with the enclosure's patches one by one
        integrator.emplace(mesh, g, i);
        row = integrator->integrate(tolerance_of(options));
    }
    if (debug) {
        debug->regions = integrator->regions(), debug->refined = integrator->refined();
        debug->far = integrator->far_entries();
        debug->second = integrator->second_level_entries();
        if (debug->entry != RowDebug::kNone) debug->how = integrator->describe(debug->entry);
    }
    return std::move(*row);
}

}  // namespace lambert::formfactor
