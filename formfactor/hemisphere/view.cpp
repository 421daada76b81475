#include "formfactor/hemisphere/view.h"

#include "formfactor/hemisphere/entry_geometry.h"
#include "formfactor/hemisphere/tolerances.h"
#include "formfactor/shaft.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace lambert::formfactor::hemisphere {

Point3 View::to_local(const Point3 &p) const {
    const Vector3 d = p - origin_;
    return Point3(glm::dot(d, t_), glm::dot(d, b_), glm::dot(d, n_));
}

bool View::clip_above(std::span<const Point3> poly, const Normal3 &nk, Source &s) const {
    s.count = 0;
    std::array<Point3, PatchGeometry::kMaxFaceCorners> local;
    bool any = false;
    for (std::size_t m = 0; m < poly.size(); ++m) {
        local[m] = to_local(poly[m]);
        any |= local[m].z > lift_;
    }
    if (!any) return false;
    // Clip to height > lift (Sutherland–Hodgman on the third coordinate).
    const std::size_t n = poly.size();
    for (std::size_t m = 0; m < n; ++m) {
        const Point3 &p = local[(m + n - 1) % n], &q = local[m];
        const double sp = p.z - lift_, sq = q.z - lift_;
        if ((sp > 0) != (sq > 0)) s.q[s.count++] = p + (sp / (sp - sq)) * (q - p);
        if (sq > 0) s.q[s.count++] = q;
    }
    if (s.count < 3) return false;
    s.n = {glm::dot(nk, t_), glm::dot(nk, b_), glm::dot(nk, n_)};
    s.d = glm::dot(nk, poly[0] - origin_);
    s.low = s.high = s.q[0].z;
    for (int m = 1; m < s.count; ++m) s.low = std::min(s.low, s.q[m].z), s.high = std::max(s.high, s.q[m].z);
    return true;
}

View::View(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, const std::vector<std::uint8_t> *include,
           std::pair<std::uint32_t, std::uint32_t> lumped)
    : mesh_(mesh), lumped_(lumped), cull_shells_(include == nullptr) {
    if (lumped.first < lumped.second && include) throw std::logic_error("hemisphere::View: lumped patches need every blocker in the view");
    const Patch &pi = mesh.patches[i];
    origin_ = pi.centroid;
    n_ = pi.normal;
    const auto c = g.polygon(i);
    t_ = glm::normalize(c[1] - c[0]);
    b_ = glm::cross(n_, t_);
    lift_ = kLift * g.scene_diagonal;
    // Faces (PatchGeometry::face) go in as one polygon each, where any of their patches is in the
    // view, and so do solids (PatchGeometry::solid_corners) other than patch i's own, as their
    // outlines from points outside them (from a point inside or on one, its patches or faces go
    // in). Their patches (members_) are then clipped to the leaves that hold them (view()).
    std::vector<std::vector<Source>> face_members(g.face_patches.size());
    std::vector<std::uint8_t> face_in(g.face_patches.size(), 0);
    std::vector<std::vector<Source>> solid_members(g.shell_outward.size());
    const std::vector<int> hiders = nearest_solids(g, i, include);
    for (std::uint32_t k = 0; k < mesh.patches.size(); ++k) {
        if (k == i || (include && !(*include)[k])) continue;
        if (k >= lumped.first && k < lumped.second) {
            if (g.blocks[k]) throw std::logic_error("hemisphere::View: a lumped patch can block");
            continue;
        }
        Source s{};
        s.patch = k;
        s.shell = g.shell[k];
        if (!clip_above(g.polygon(k), mesh.patches[k].normal, s)) continue;
        ++patches_;
        if (hidden_from_row(g, i, k, hiders)) continue;
        if (s.shell >= 0 && s.shell != g.shell[i] && !g.solid_corners[s.shell].empty()) solid_members[s.shell].push_back(s);
        const int f = g.blocks[k] ? g.face[k] : -1;
        if (f >= 0) {
            face_in[f] = 1;
            face_members[f].push_back(s);
            continue;
        }
        s.order = glm::length(mesh.patches[k].centroid - origin_) - 0.5 * g.diameter[k];
        sources_.push_back(s);
    }
    add_faces(g, face_in);
    std::vector<std::vector<Source>> solid_parts;
    add_solids(g, solid_members, solid_parts);
    sort_sources(face_members, solid_parts);
    find_member_edges(g);
    plane_front_.assign(solid_planes_.size(), 0);
    e_.resize(sources_.size());
    lines_.resize(sources_.size());
    visible_.assign(sources_.size(), 0);
    tree_ = VisibilityBsp(sources_.size());
    outline_.assign(solids_.size(), 0);
    front_of_.assign(solids_.size(), {0, 0});
    for (int k = 0; k < static_cast<int>(sources_.size()); ++k) {
        const Source &s = sources_[k];
        (s.group() || g.blocks[s.patch] ? sequence_ : hull_).push_back(k);
    }
    sum_.assign(mesh.radiating_patches, 0.0);
    counted_.assign(mesh.radiating_patches, 0);
    prepare_shells(g, i);
}

// A patch that one convex solid hides from all of patch i (hides_all) is seen from no point of
// the row and hides only what that solid hides: it is left out of the views (a fin behind the
// next fin of a heat sink, a wall behind the building across the street). The candidates are
// the few solids nearest patch i that reach in front of its plane (with `include`, of those
// with a patch in the view, which then goes in as the solid's outline), and a patch is tried
// against one only where the segment between the two centroids meets it. The candidates'
// own patches are never left out, so that each candidate is in the view to do the hiding.
std::vector<int> View::nearest_solids(const PatchGeometry &g, std::uint32_t i, const std::vector<std::uint8_t> *include) const {
    constexpr std::size_t kHiders = 4;
    const double eps = kSceneEps * g.scene_diagonal;
    const Plane plane_i{n_, glm::dot(n_, Vector3(origin_))};
    std::vector<std::uint8_t> in_view;
    if (include) {
        in_view.assign(g.shell_planes.size(), 0);
        for (std::size_t k = 0; k < include->size(); ++k)
            if ((*include)[k] && g.shell[k] >= 0) in_view[static_cast<std::size_t>(g.shell[k])] = 1;
    }
    std::vector<std::pair<double, int>> near;
    for (std::size_t s = 0; s < g.shell_planes.size(); ++s) {
        if (g.shell_planes[s].empty() || !g.shell_outward[s] || static_cast<int>(s) == g.shell[i] || (include && !in_view[s])) continue;
        const Point3 &lo = g.shell_lo[s], &hi = g.shell_hi[s];
        bool in_front = false;
        for (int c = 0; c < 8 && !in_front; ++c) in_front = plane_i.side({c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z}) > eps;
        if (!in_front) continue;
        near.push_back({glm::length(glm::max(glm::max(lo - origin_, origin_ - hi), Vector3(0.0))), static_cast<int>(s)});
    }
    const std::size_t keep = std::min(kHiders, near.size());
    std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(keep), near.end());
    std::vector<int> out;
    for (std::size_t k = 0; k < keep; ++k) out.push_back(near[k].second);
    return out;
}

bool View::hidden_from_row(const PatchGeometry &g, std::uint32_t i, std::uint32_t k, std::span<const int> hiders) const {
    const double eps = kSceneEps * g.scene_diagonal;
    if (std::find(hiders.begin(), hiders.end(), g.shell[k]) != hiders.end()) return false;
    for (const int s : hiders) {
        const std::vector<Plane> &planes = g.shell_planes[static_cast<std::size_t>(s)];
        if (!meets_solid(origin_, mesh_.patches[k].centroid, planes, eps)) continue;
        if (hides_all(g.polygon(i), g.polygon(k), planes, eps)) return true;
    }
    return false;
}

void View::add_faces(const PatchGeometry &g, const std::vector<std::uint8_t> &face_in) {
    for (std::size_t f = 0; f < face_in.size(); ++f) {
        if (!face_in[f]) continue;
        const std::uint32_t first = g.face_patches[f][0];
        Source s{};
        s.kind = Source::Kind::face;
        s.shell = g.shell[first];
        const std::vector<Point3> &poly = g.face_polygon[f];
        if (!clip_above(poly, mesh_.patches[first].normal, s)) continue;
        Point3 centre(0.0);
        for (const Point3 &p : poly) centre += p / double(poly.size());
        double radius = 0;
        for (const Point3 &p : poly) radius = std::max(radius, glm::length(p - centre));
        s.order = glm::length(centre - origin_) - radius;
        s.face = static_cast<int>(f);
        sources_.push_back(s);
    }
}

void View::add_solids(const PatchGeometry &g, std::vector<std::vector<Source>> &solid_members, std::vector<std::vector<Source>> &solid_parts) {
    // A solid's corners above the lift: its own, and where its edges (two corners on two of
    // its planes) cross the lift.
    solid_of_shell_.assign(g.shell_outward.size(), -1);
    for (std::size_t shell = 0; shell < solid_members.size(); ++shell) {
        if (solid_members[shell].empty()) continue;
        const std::vector<Point3> &corners = g.solid_corners[shell];
        const std::vector<std::uint64_t> &masks = g.solid_corner_planes[shell];
        std::array<Point3, PatchGeometry::kMaxSolidCorners> local;
        for (std::size_t m = 0; m < corners.size(); ++m) local[m] = to_local(corners[m]);
        Source s{};
        s.kind = Source::Kind::solid;
        s.shell = -1;
        s.solid = static_cast<int>(solids_.size());
        s.d = 1;  // e_: set per view
        bool fits = true;
        auto add = [&](const Point3 &p) {
            if (s.count == kSourceCorners) fits = false;
            else s.q[s.count++] = p;
        };
        for (std::size_t a = 0; a < corners.size(); ++a) {
            if (local[a].z > lift_) add(local[a]);
            for (std::size_t b = a + 1; b < corners.size(); ++b)
                if (std::popcount(masks[a] & masks[b]) >= 2 && (local[a].z > lift_) != (local[b].z > lift_))
                    add(local[a] + ((local[a].z - lift_) / (local[a].z - local[b].z)) * (local[b] - local[a]));
        }
        if (!fits || s.count < 4) continue;
        Point3 centre(0.0);
        s.low = s.high = s.q[0].z;
        for (int m = 0; m < s.count; ++m) centre += s.q[m] / double(s.count), s.low = std::min(s.low, s.q[m].z), s.high = std::max(s.high, s.q[m].z);
        double radius = 0;
        for (int m = 0; m < s.count; ++m) radius = std::max(radius, glm::length(s.q[m] - centre));
        s.order = glm::length(Vector3(centre)) - radius;
        const Solid solid{static_cast<int>(solid_planes_.size()), static_cast<int>(g.shell_planes[shell].size())};
        for (const Plane &h : g.shell_planes[shell])
            solid_planes_.push_back({{glm::dot(h.n, t_), glm::dot(h.n, b_), glm::dot(h.n, n_)}, h.d - glm::dot(h.n, Vector3(origin_))});
        solid_of_shell_[shell] = s.solid;
        solids_.push_back(solid);
        solid_parts.push_back(std::move(solid_members[shell]));
        sources_.push_back(s);
    }
}

void View::sort_sources(const std::vector<std::vector<Source>> &face_members, const std::vector<std::vector<Source>> &solid_parts) {
    // Nearer first: the near polygons split the plane first and hide most of the rest at once.
    std::sort(sources_.begin(), sources_.end(), [](const Source &a, const Source &b) {
        if (a.order != b.order) return a.order < b.order;
        if (a.kind != b.kind) return a.kind < b.kind;
        if (a.patch != b.patch) return a.patch < b.patch;
        return a.face < b.face || (a.face == b.face && a.solid < b.solid);
    });
    members_of_.assign(sources_.size(), {0, 0});
    for (std::size_t k = 0; k < sources_.size(); ++k) {
        if (!sources_[k].group()) continue;
        if (sources_[k].solid >= 0) solids_[sources_[k].solid].source = static_cast<int>(k);
        const std::vector<Source> &m = sources_[k].solid >= 0 ? solid_parts[sources_[k].solid] : face_members[sources_[k].face];
        members_of_[k] = {static_cast<int>(members_.size()), static_cast<int>(m.size())};
        members_.insert(members_.end(), m.begin(), m.end());
    }
}

void View::find_member_edges(const PatchGeometry &g) {
    // Which edges of the members can cut a leaf of their face or solid (view()): those inside
    // its projection. An edge on a face's boundary cannot; nor can an edge that a solid's member
    // shares with another of the solid's planes where x does not see that plane's front (the
    // edge is on the outline then).
    const double eps = kLift * g.scene_diagonal;
    member_edges_.assign(members_.size(), {});
    for (std::size_t k = 0; k < sources_.size(); ++k) {
        const Source &s = sources_[k];
        if (!s.group()) continue;
        const auto [first, count] = members_of_[k];
        for (int m = first; m < first + count; ++m) {
            const Source &member = members_[static_cast<std::size_t>(m)];
            std::array<int, kSourceCorners> &across = member_edges_[static_cast<std::size_t>(m)];
            across.fill(kCuts);
            for (int e = 0; e < member.count; ++e) {
                const Point3 &a = member.q[e], &b = member.q[e + 1 == member.count ? 0 : e + 1];
                if (s.solid < 0) {  // on an edge of the face's polygon (clipped as the member is)?
                    for (int f = 0; f < s.count && across[e] == kCuts; ++f) {
                        const Point3 &p = s.q[f], &q = s.q[f + 1 == s.count ? 0 : f + 1];
                        const double length = glm::length(q - p);
                        if (!(length > 0)) continue;
                        const Vector3 d = (q - p) / length;
                        auto off = [&](const Point3 &r) { return glm::length(glm::cross(r - p, d)); };
                        if (off(a) <= eps && off(b) <= eps) across[e] = kBoundary;
                    }
                    continue;
                }
                const Solid &solid = solids_[static_cast<std::size_t>(s.solid)];
                for (int h = solid.planes; h < solid.planes + solid.plane_count && across[e] == kCuts; ++h) {
                    const LocalPlane &plane = solid_planes_[static_cast<std::size_t>(h)];
                    if (glm::dot(plane.n, member.n) > kSameDirection) continue;  // the member's own plane
                    if (std::abs(glm::dot(plane.n, a) - plane.d) <= eps && std::abs(glm::dot(plane.n, b) - plane.d) <= eps) across[e] = h;
                }
            }
        }
    }
}

void View::prepare_shells(const PatchGeometry &g, std::uint32_t i) {
    // The shells whose boxes keep clear of patch i's: patch i, being connected, lies on one side.
    const auto c = g.polygon(i);
    outward_ = g.shell_outward;
    const std::size_t shells = outward_.size();
    cull_.assign(shells, 0);
    decided_.assign(shells, 0);
    settled_.resize(shells), nearest_.resize(shells), facing_.resize(shells), unsure_.resize(shells);
    Point3 ilo = c[0], ihi = c[0];
    for (const Point3 &p : c) ilo = glm::min(ilo, p), ihi = glm::max(ihi, p);
    apart_.resize(shells);
    for (std::size_t s = 0; s < shells; ++s)
        apart_[s] = glm::any(glm::lessThan(g.shell_hi[s] + lift_, ilo)) || glm::any(glm::lessThan(ihi + lift_, g.shell_lo[s]));
    // A shell none of whose patches goes in the tree (a room's walls, which cannot block) needs
    // no side: its back faces are left out by the test for what cannot block, or never seen.
    std::vector<std::uint8_t> inserted(shells, 0);
    for (const int k : sequence_)
        if (sources_[k].shell >= 0) inserted[static_cast<std::size_t>(sources_[k].shell)] = 1;
    for (std::size_t s = 0; s < shells; ++s)
        if (!inserted[s]) decided_[s] = 1;
}

// A shell's back faces are hidden from every point on the side its normals face: a ray from
// there that meets the back of a face has crossed the shell before, at the front of one.
// Which side x is on is decided by the first face of the shell that a ray from x meets (its
// front: the side the normals face; none: the unbounded side), for a ray in a direction that
// meets no edge of the shell. A shell stays uncut when three directions do not settle it.
void View::find_hidden_shells() {
    if (outward_.empty()) return;
    constexpr std::array<Point2, 3> kProbes{Point2{0.1234567, 0.0576543}, Point2{-0.0711213, 0.1597531}, Point2{0.0412311, -0.1129873}};
    std::vector<std::uint8_t> &settled = settled_;
    settled = decided_;  // shells apart from patch i: one side for all of it, found at its first point
    for (std::size_t c = 0; c < cull_.size(); ++c)
        if (!settled[c]) cull_[c] = 0;
    for (std::size_t c = 0; c < cull_.size(); ++c) settled[c] |= in_outline(static_cast<int>(c));  // its patches are not inserted
    std::vector<double> &nearest = nearest_;
    std::vector<int> &facing = facing_;  // −1 none met, 0 a back face, 1 a front face
    std::vector<std::uint8_t> &unsure = unsure_;
    for (const Point2 &p : kProbes) {
        if (std::all_of(settled.begin(), settled.end(), [](std::uint8_t s) { return s != 0; })) break;
        std::fill(nearest.begin(), nearest.end(), std::numeric_limits<double>::infinity());
        std::fill(facing.begin(), facing.end(), -1);
        std::fill(unsure.begin(), unsure.end(), 0);
        for (std::size_t k = 0; k < sources_.size(); ++k) {
            const Source &s = sources_[k];
            if (s.shell < 0 || settled[s.shell]) continue;
            // Is p inside the projected polygon, by more than a relative 1e-9?
            int positive = 0, negative = 0;
            for (int m = 0; m < s.count; ++m) {
                const Point3 &a3 = s.q[m], &b3 = s.q[m + 1 == s.count ? 0 : m + 1];
                const Point2 a = projection(a3), b = projection(b3);
                const Vector2 e = b - a;
                const double len = glm::length(e), cross = e.x * (p.y - a.y) - e.y * (p.x - a.x);
                if (std::abs(cross) <= kProbeMargin * len * (1 + glm::length(p) + glm::length(a))) ++positive, ++negative;
                else if (cross > 0) ++positive;
                else ++negative;
            }
            if (positive < s.count && negative < s.count) continue;  // p is outside
            if (positive + negative > s.count) {  // on an edge
                unsure[s.shell] = 1;
                continue;
            }
            const double h = depth(static_cast<int>(k), p);
            if (h < nearest[s.shell]) nearest[s.shell] = h, facing[s.shell] = e_[k] < 0 ? 1 : 0;
        }
        for (std::size_t c = 0; c < outward_.size(); ++c) {
            if (settled[c] || unsure[c]) continue;
            settled[c] = 1;
            cull_[c] = facing[c] < 0 ? outward_[c] : static_cast<std::uint8_t>(facing[c]);
            decided_[c] = apart_[c];
        }
    }
}

double View::depth(int source, const Point2 &p) const {
    // The ray x + s (u, v, 1) meets n · q = d at s = (d − n · x) / (n · (u, v, 1)), at height s
    // above i's plane; clamped to the polygon's heights against rounding where it is seen edge-on.
    const Source &s = sources_[source];
    if (s.solid >= 0) {
        // Where the ray enters the solid: the farthest of its front planes along it (a ray that
        // meets one only behind x, or runs along it, misses the solid: rounding at the outline).
        double h = s.low;
        const auto [first, count] = front_of_[s.solid];
        for (int m = first; m < first + count; ++m) {
            const auto &[n, e] = front_[m];
            const double along = n.x * p.x + n.y * p.y + n.z;
            if (along < 0) h = std::max(h, e / along);
        }
        return std::min(h, s.high);
    }
    const double along = s.n.x * p.x + s.n.y * p.y + s.n.z;
    if (along == 0) return s.high;  // a ray in the plane: no nearer than anything else on it
    const double h = e_[source] / along;
    return h >= s.low ? std::min(h, s.high) : s.low;
}


double View::lowest(int source, const Polygon2 &p, const Box &box) const {
    const Source &s = sources_[source];
    if (s.solid < 0) {
        // 1 / height is affine over a plane's fragment: its least height is at a corner.
        double low = std::numeric_limits<double>::infinity();
        for (int k = 0; k < p.n; ++k) low = std::min(low, depth(source, p.v[k]));
        return low;
    }
    // A solid's least height over a fragment is not at a corner (a box's corner pointing at
    // x), but it is at least each front plane's least, which is: the greatest of those.
    // (A plane's height e / along, with e < 0, is least where along is most negative; over
    // the fragment's bounding box, where along < 0 all over it, along is affine and its
    // least, at a corner of the box, bounds the fragment's.)
    double low = s.low;
    const auto [first, count] = front_of_[s.solid];
    for (int m = first; m < first + count; ++m) {
        const auto &[n, e] = front_[m];
        const double centre = n.x * box.centre.x + n.y * box.centre.y + n.z;
        const double reach = std::abs(n.x) * box.half.x + std::abs(n.y) * box.half.y;
        if (centre + reach < 0) low = std::max(low, e / (centre - reach));
    }
    return std::min(low, s.high);
}

void View::view(const Point3 &x, std::vector<std::pair<std::uint32_t, double>> &out, const std::vector<std::uint8_t> *wanted) {
    auto want = [&](std::uint32_t patch) { return patch < mesh_.radiating_patches && (!wanted || (*wanted)[patch]); };
    const Vector3 dx = x - origin_;
    x_ = {glm::dot(dx, t_), glm::dot(dx, b_)};
    tree_.clear();
    for (std::size_t k = 0; k < sources_.size(); ++k) e_[k] = e_of(sources_[k]);
    outline_solids();
    if (cull_shells_) find_hidden_shells();
    touched_.clear();
    insert_blockers();
    add_hulls(want);
    sum_leaves(want);
    add_members(want);
    std::sort(touched_.begin(), touched_.end());
    out.clear();
    for (std::uint32_t j : touched_) {
        out.push_back({j, std::max(0.0, sum_[j])});
        sum_[j] = 0, counted_[j] = 0;
    }
    // The next point (of the same patch) sees much the same: what this one saw goes in first there.
    std::stable_partition(sequence_.begin(), sequence_.end(), [&](int k) { return visible_[k] != 0; });
}

void View::outline_solids() {
    // A solid goes in as its outline from points more than the lift outside it. Its planes that x
    // sees the front of by more than 1e-3 of the lift (faces seen nearer edge-on cover nothing)
    // give the depth over the outline.
    front_.clear();
    for (std::size_t m = 0; m < solids_.size(); ++m) {
        const Solid &solid = solids_[m];
        const int first = static_cast<int>(front_.size());
        double outside = 0;
        for (int h = solid.planes; h < solid.planes + solid.plane_count; ++h) {
            const LocalPlane &p = solid_planes_[h];
            const double e = e_of(p.n, p.d);
            outside = std::max(outside, -e);
            const bool front = e < -1e-3 * lift_;
            plane_front_[static_cast<std::size_t>(h)] = front;
            if (front) front_.push_back({p.n, e});
        }
        front_of_[m] = {first, static_cast<int>(front_.size()) - first};
        outline_[m] = outside > lift_;
        e_[solid.source] = outline_[m] ? -1.0 : 1.0;
    }
}

void View::insert_blockers() {
    Polygon2 projected;
    const Depth depth{*this};
    for (const int k : sequence_) {
        const Source &s = sources_[k];
        if (s.solid >= 0) {
            if (!outline_[s.solid]) continue;  // x is inside or on it: its patches go in
        } else {
            if (in_outline(s.shell)) continue;  // in its solid's outline
            if (s.shell >= 0 && cull_[s.shell] && e_[k] >= 0) continue;  // the back of a shell seen from outside it
        }
        if (!project(s, projected)) continue;  // seen edge-on
        std::array<Line, kSourceCorners> &lines = lines_[k];
        for (int m = 0; m < projected.n; ++m) lines[m] = line_through(projected.v[m], projected.v[m + 1 == projected.n ? 0 : m + 1]);
        tree_.insert(k, projected, std::span<const Line>(lines.data(), static_cast<std::size_t>(projected.n)), depth);
    }
}

// What cannot block lies behind every blocker whose leaves its projection reaches, and nothing
// comes after it there: its fragments in empty leaves are what it shows, summed at once. One
// seen from the back, or one that radiates nothing (obstruction-only), gives nothing and hides
// nothing.
template <class Want>
void View::add_hulls(Want &&want) {
    Polygon2 projected;
    for (const int k : hull_) {
        const Source &s = sources_[k];
        if (in_outline(s.shell)) continue;  // its solid's member
        if (e_[k] < 0 && want(s.patch) && project(s, projected))
            tree_.descend_behind(projected, [&](int, const Polygon2 &g) { add(s.patch, contour(g.v.data(), static_cast<std::size_t>(g.n))); });
    }
}

// The contour integrals of the leaves seen from the front (with lumped patches, of every leaf
// that holds anything: what x sees of them is the rest).
template <class Want>
void View::sum_leaves(Want &&want) {
    std::fill(visible_.begin(), visible_.end(), 0);
    grouped_.clear();
    const bool lumping = lumped_.first < lumped_.second;
    double covered = 0;
    const std::vector<VisibilityBsp::Node> &nodes = tree_.nodes();
    for (int leaf = 0; leaf < static_cast<int>(nodes.size()); ++leaf) {
        const VisibilityBsp::Node &node = nodes[leaf];
        if (!node.leaf() || node.label < 0) continue;
        visible_[node.label] = 1;
        const Source &s = sources_[node.label];
        const std::uint32_t patch = s.patch;
        const bool front = e_[node.label] < 0;
        if (front && s.group()) grouped_.push_back({node.label, leaf});
        const bool counted = front && !s.group() && want(patch);  // radiates nothing, not wanted, or a face or solid (add_members)
        if (!counted && !lumping) continue;
        const std::span<const Point2> cell = tree_.cell(node);
        const double f = contour(cell.data(), cell.size());
        covered += f;
        if (counted) add(patch, f);
    }
    if (lumping && want(lumped_.first)) {
        counted_[lumped_.first] = 1, touched_.push_back(lumped_.first);
        sum_[lumped_.first] = 1 - covered;
    }
    std::stable_sort(grouped_.begin(), grouped_.end(), [](const auto &a, const auto &b) { return a.first < b.first; });
}

// A face's or solid's patches (those of a solid that x sees the front of): each one's
// projection, cut down to each leaf that holds its face or solid, or whole where its face or
// solid is seen whole.
template <class Want>
void View::add_members(Want &&want) {
    Polygon2 projected;
    for (const int k : sequence_) {
        const Source &s = sources_[k];
        if (!s.group() || !visible_[k] || e_[k] >= 0) continue;
        const auto leaves = std::equal_range(grouped_.begin(), grouped_.end(), std::pair<int, int>{k, -1},
                                             [](const auto &a, const auto &b) { return a.first < b.first; });
        const auto [first, count] = members_of_[k];
        for (int m = first; m < first + count; ++m) {
            const Source &member = members_[m];
            if (!want(member.patch) || (s.solid >= 0 && e_of(member) >= 0) || !project(member, projected)) continue;  // (a solid's back)
            if (tree_.intact(k)) add(member.patch, contour(projected.v.data(), static_cast<std::size_t>(projected.n)));
            else add_member_parts(m, projected, std::span<const std::pair<int, int>>(leaves.first, leaves.second));
        }
    }
}

View::Where View::place(const Polygon2 &p, std::span<const Point2> cell) {
    const int n = static_cast<int>(cell.size());
    double area = 0;  // the cell's orientation, fanned from its first corner
    for (int k = 1; k + 1 < n; ++k) {
        const Vector2 u = cell[k] - cell[0], w = cell[k + 1] - cell[0];
        area += u.x * w.y - u.y * w.x;
    }
    bool inside = true;
    for (int k = 0; k < n; ++k) {
        const Point2 &a = cell[k], &b = cell[k + 1 == n ? 0 : k + 1];
        if (a == b) continue;
        const Line line = area > 0 ? line_through(a, b) : line_through(b, a);
        const double margin = 16 * kRelEps * (1 + std::abs(a.x) + std::abs(a.y) + std::abs(b.x) + std::abs(b.y));
        int in = 0, out = 0;
        for (int c = 0; c < p.n; ++c) {
            const double side = line.side(p.v[c]);
            in += side > margin, out += side < -margin;
        }
        if (out == p.n) return Where::outside;
        inside &= in == p.n;
    }
    return inside ? Where::inside : Where::across;
}

void View::add_member_parts(int m, const Polygon2 &projected, std::span<const std::pair<int, int>> leaves) {
    const Source &member = members_[m];
    const Extent box = extent_of(projected.v.data(), projected.n);
    // The lines of its edges that can cut a leaf (member_edges_), their insides its own.
    Polygon2 corners;  // its corners' projections, one for each of its edges (none dropped, as project() may)
    corners.n = member.count;
    for (int c = 0; c < member.count; ++c) corners.v[c] = projection(member.q[c]);
    const bool counter_clockwise = signed_area(corners) > 0;
    std::array<Line, kSourceCorners> edges;
    int cutting = 0;
    const std::array<int, kSourceCorners> &across = member_edges_[static_cast<std::size_t>(m)];
    for (int e = 0; e < member.count; ++e) {
        if (across[e] == kBoundary || (across[e] >= 0 && !plane_front_[static_cast<std::size_t>(across[e])])) continue;
        const Point2 &a = corners.v[e], &b = corners.v[e + 1 == member.count ? 0 : e + 1];
        if (a != b) edges[cutting++] = counter_clockwise ? line_through(a, b) : line_through(b, a);
    }
    // The member's box cuts first where a leaf reaches beyond it, at the box's own tolerance: a
    // cell can reach the horizon (corners ~1e8 out), where a split's tolerance, relative to the
    // polygon's reach, is ~1e-4, and corners that near a cutting line snap onto it (a wall's
    // patch seen from the ground came out 0.4 % short, another 1 %).
    const std::array<Line, 4> box_sides{line_through(box.lo, {box.hi.x, box.lo.y}), line_through({box.hi.x, box.lo.y}, box.hi),
                                        line_through(box.hi, {box.lo.x, box.hi.y}), line_through({box.lo.x, box.hi.y}, box.lo)};
    const double box_eps = kRelEps * std::max({1.0, std::abs(box.lo.x) + std::abs(box.lo.y), std::abs(box.hi.x) + std::abs(box.hi.y),
                                               std::abs(box.lo.x) + std::abs(box.hi.y), std::abs(box.hi.x) + std::abs(box.lo.y)});
    for (const auto &[label, leaf] : leaves) {
        const VisibilityBsp::Node &node = tree_.node(leaf);
        if (tree_.extent(leaf).misses(box)) continue;
        const std::span<const Point2> cell = tree_.cell(node);
        // All or nothing without a cut where the member's corners lie clear of every edge of the
        // cell (by the precision of a line through the edge's ends): the leaves tile the plane,
        // so a member wholly inside one has no part in the others.
        const Where where = place(projected, cell);
        if (where == Where::outside) continue;
        if (where == Where::inside) {
            add(member.patch, contour(projected.v.data(), static_cast<std::size_t>(projected.n)));
            break;
        }
        Polygon2 part, in, behind;
        part.n = static_cast<int>(cell.size());
        std::copy(cell.begin(), cell.end(), part.v.begin());
        std::fill(part.tag.begin(), part.tag.begin() + part.n, -1);
        // As in the tree's descent: the box passes most lines at once, and most parts are surely no slivers.
        bool empty = false;
        VisibilityBsp::Shape shape = VisibilityBsp::measure(part);
        const Extent reach = extent_of(part.v.data(), part.n);
        if (shape.eps > 16 * box_eps && (reach.lo.x < box.lo.x || reach.lo.y < box.lo.y || reach.hi.x > box.hi.x || reach.hi.y > box.hi.y))
            for (const Line &side : box_sides) {
                int clear = shape.box.side(side, box_eps);
                if (clear == 0) clear = split(part, box_eps, side, -1, in, behind);
                if (clear < 0) {
                    empty = true;
                    break;
                }
                if (clear == 0) copy(in, part), shape = VisibilityBsp::measure(part);
            }
        for (int e = 0; e < cutting && !empty; ++e) {
            const int clear = shape.box.side(edges[e], shape.eps);
            if (clear != 0) {
                empty = clear < 0;
                continue;
            }
            Cut cut;
            const int side = split(part, shape.eps, edges[e], -1, in, behind, &cut);
            if (side < 0) empty = true;
            else if (side == 0) {
                empty = !surely_solid(cut, cut.front, shape.box) && sliver(in);
                copy(in, part);
                shape = VisibilityBsp::measure(part);
            }
        }
        if (!empty) add(member.patch, contour(part.v.data(), static_cast<std::size_t>(part.n)));
    }
}

bool View::project(const Source &s, Polygon2 &out) const {
    out.n = 0;
    if (s.solid >= 0) {
        // The convex hull of the corners' projections, counter-clockwise.
        std::array<Point2, kSourceCorners> p;
        for (int m = 0; m < s.count; ++m) p[m] = projection(s.q[m]);
        out.n = convex_hull(p.data(), s.count, out.v.data());
        for (int m = 0; m < out.n; ++m) out.tag[m] = m;
        return out.n >= 3 && !sliver(out);
    }
    for (int m = 0; m < s.count; ++m) {  // corners that project onto the one before are dropped: no zero-length edge
        const Point2 p = projection(s.q[m]);
        if (out.n == 0 || p != out.v[out.n - 1]) out.v[out.n] = p, out.tag[out.n] = out.n, ++out.n;
    }
    while (out.n > 1 && out.v[0] == out.v[out.n - 1]) --out.n;
    if (signed_area(out) < 0) std::reverse(out.v.begin(), out.v.begin() + out.n);
    return !sliver(out);
}

int View::seen(const Vector3 &d) const {
    const double h = glm::dot(d, n_);
    if (h <= 0 || tree_.empty()) return -1;
    const Point2 p(glm::dot(d, t_) / h, glm::dot(d, b_) / h);
    const int k = tree_.leaf_at(p);
    if (const int label = tree_.node(k).label; label >= 0) {
        const Source &s = sources_[label];
        if (!s.group()) return static_cast<int>(s.patch);
        const auto [first, count] = members_of_[label];  // the face's or solid's patch whose projection holds p
        for (int m = first; m < first + count; ++m) {
            const Source &member = members_[m];
            if (s.solid >= 0 && e_of(member) >= 0) continue;  // a solid's back
            if (Polygon2 q; project(member, q) && inside(q, p)) return static_cast<int>(member.patch);
        }
        return -1;
    }
    // Nothing that can block: the one patch of those that cannot whose projection holds p (seen
    // from the front, as view() takes them).
    Polygon2 projected;
    for (const int s : hull_) {
        if (in_outline(sources_[s].shell) || e_[s] >= 0) continue;
        if (project(sources_[s], projected) && inside(projected, p)) return static_cast<int>(sources_[s].patch);
    }
    return -1;
}

}  // namespace lambert::formfactor::hemisphere
