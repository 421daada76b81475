// The shared per-patch geometry of the form-factor methods (patch_geometry.h).
#include "formfactor/patch_geometry.h"

#include "core/frame.h"
#include "core/weld.h"
#include "formfactor/hemisphere/entry_geometry.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <set>

namespace lambert::formfactor {

PatchGeometry::PatchGeometry(const PatchMesh &mesh) {
    const std::size_t n = mesh.patches.size();
    corners.resize(n);
    count.resize(n);
    diameter.resize(n);
    radius.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        std::array<Point3, 4> storage;
        const auto c = mesh.corners(i, storage);
        count[i] = static_cast<int>(c.size());
        for (std::size_t k = 0; k < c.size(); ++k) corners[i][k] = c[k];
        double d = 0;
        for (std::size_t a = 0; a < c.size(); ++a)
            for (std::size_t b = a + 1; b < c.size(); ++b) d = std::max(d, glm::length(c[a] - c[b]));
        diameter[i] = d;
        double r = 0;
        for (const Point3 &p : c) r = std::max(r, glm::length(p - mesh.patches[i].centroid));
        radius[i] = r;
    }
    if (n > 0) {
        Point3 lo = corners[0][0], hi = lo;
        for (std::uint32_t i = 0; i < n; ++i)
            for (const Point3 &p : polygon(i)) lo = glm::min(lo, p), hi = glm::max(hi, p);
        scene_diagonal = glm::length(hi - lo);
    }
    parallelogram.resize(n);
    first_fan_fraction.resize(n, 1.0);
    for (std::uint32_t i = 0; i < n; ++i) {
        if (count[i] != 4) continue;
        const auto &c = corners[i];
        parallelogram[i] = glm::length((c[0] + c[2]) - (c[1] + c[3])) <= 1e-12 * (glm::length(c[2] - c[0]) + glm::length(c[3] - c[1]));
        const double a0 = glm::length(glm::cross(c[1] - c[0], c[2] - c[0])), a1 = glm::length(glm::cross(c[2] - c[0], c[3] - c[0]));
        first_fan_fraction[i] = a0 / (a0 + a1);
    }
    find_blockers(*this, mesh);
    bvh = PolygonBvh(corners, count, blocks);
    find_faces(*this, mesh);  // (find_shells caps open loops that a face covers)
    find_shells(*this);
    enclosed = is_enclosed(*this, mesh);
    find_convex_shells(*this, mesh);
    find_feet(*this, mesh);
    find_tiles(*this, mesh);
}

void find_blockers(PatchGeometry &g, const PatchMesh &mesh) {
    const std::size_t n = g.corners.size();
    g.blocks.assign(n, 0);
    g.scene_in_front.assign(n, 0);
    const double eps = 1e-9 * g.scene_diagonal;
    // Patches of one surface come one after another and mostly share its plane: the last plane's
    // answer is reused while the plane stays the same.
    Plane last{Vector3(0.0), 0.0};
    bool last_front = false, last_blocks = false, have_last = false;
    const PolygonBvh all(g.corners, g.count);  // whether a plane has corners on both sides, without a scan of all
    for (std::uint32_t k = 0; k < n; ++k) {
        const Plane h = plane_of(mesh.patches[k]);
        if (!(have_last && glm::length(h.n - last.n) <= 1e-12 && std::abs(h.d - last.d) <= eps)) {
            last_front = all.reaches_beyond(h, eps);
            last = h, last_blocks = last_front && all.reaches_beyond({-h.n, -h.d}, eps), have_last = true;
        }
        g.blocks[k] = last_blocks;
        g.scene_in_front[k] = last_front;
    }
}

namespace {

/// Every undirected edge of the patches that `in` selects (all where null), with the patches
/// that have it and the direction they go along it; corners welded within 1e-9 of the scene's
/// size. A patch with a degenerate edge is marked in `degenerate`.
struct EdgeUse {
    std::uint32_t patch;
    bool forward;
};
using EdgeMap = std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<EdgeUse>>;
EdgeMap edge_uses(const PatchGeometry &g, const std::vector<std::uint8_t> *in, std::vector<std::uint8_t> &degenerate,
                  std::vector<Point3> *points = nullptr, std::vector<std::array<std::uint32_t, 4>> *ids = nullptr) {
    const std::size_t n = g.corners.size();
    degenerate.assign(n, 0);
    EdgeMap edges;
    if (n == 0) return edges;
    const double eps = 1e-9 * std::max(g.scene_diagonal, 1e-300);
    Point3 origin = g.corners[0][0];
    for (std::size_t k = 0; k < n; ++k)
        for (int m = 0; m < g.count[k]; ++m) origin = glm::min(origin, g.corners[k][m]);
    std::vector<Point3> welded;
    VertexWelder welder(welded, origin, eps);
    if (ids) ids->assign(n, {});
    for (std::uint32_t k = 0; k < n; ++k) {
        if (in && !(*in)[k]) continue;
        std::array<std::uint32_t, 4> id;
        for (int m = 0; m < g.count[k]; ++m) id[m] = welder.add(g.corners[k][m]);
        if (ids) (*ids)[k] = id;
        for (int m = 0; m < g.count[k]; ++m) {
            const std::uint32_t a = id[m], b = id[(m + 1) % g.count[k]];
            if (a == b) degenerate[k] = 1;
            else edges[{std::min(a, b), std::max(a, b)}].push_back({k, a < b});
        }
    }
    if (points) *points = std::move(welded);
    return edges;
}

/// The signed volume of the cone from o over a polygon (fanned from its first corner): summed
/// over a closed surface, the volume it bounds, positive where the normals point out.
double cone_volume(std::span<const Point3> c, const Point3 &o) {
    double v = 0;
    for (std::size_t m = 1; m + 1 < c.size(); ++m) v += glm::dot(c[0] - o, glm::cross(c[m] - o, c[m + 1] - o)) / 6;
    return v;
}

/// Whether an edge joins exactly two patches that go along it in opposite directions.
bool matched(const std::vector<EdgeUse> &uses) {
    return uses.size() == 2 && uses[0].forward != uses[1].forward && uses[0].patch != uses[1].patch;
}

// A solid standing on the ground is modelled without its bottom (a building, a fin on its base
// plate), and its walls often share their lower edges with the ground's patches. Such patches
// are a closed shell once the open loops of their boundary are capped, where each cap is flat
// and the whole scene lies on one side of its plane: a segment between two points of the scene
// then cannot cross a cap, so the capped volume blocks exactly what the patches do, and a ray
// from the scene that meets the back of one of them has crossed a front face first. The
// patches are joined across edges where they fold convexly (each one's corners on or behind
// the other's plane), so the ground is not part of the buildings standing on it.
/// Whether a blocking face (PatchGeometry::face_polygon) or patch in plane h (either way
/// round) holds every corner of `cap`: a segment that crosses the cap crosses it too (a table
/// leg's open top under the table's underside).
bool covered(const PatchGeometry &g, const Plane &h, const std::vector<Point3> &cap, double eps) {
    auto holds = [&](std::span<const Point3> polygon) {
        if (polygon.size() < 3 || std::any_of(polygon.begin(), polygon.end(), [&](const Point3 &p) { return std::abs(h.side(p)) > eps; }))
            return false;
        const Vector3 area = vector_area(polygon);
        for (std::size_t k = 0; k < polygon.size(); ++k) {
            const Point3 &a = polygon[k], &b = polygon[(k + 1) % polygon.size()];
            const double length = glm::length(b - a);
            for (const Point3 &p : cap)
                if (glm::dot(glm::cross(b - a, p - a), area) < -eps * length * glm::length(area)) return false;
        }
        return true;
    };
    for (const std::vector<Point3> &face : g.face_polygon)
        if (holds(face)) return true;
    for (std::uint32_t k = 0; k < g.corners.size(); ++k)
        if (g.blocks[k] && g.face[k] < 0 && holds(g.polygon(k))) return true;
    return false;
}

void find_capped_shells(PatchGeometry &g, const EdgeMap &edges, const std::vector<Point3> &points,
                        const std::vector<std::array<std::uint32_t, 4>> &ids, const std::vector<std::uint8_t> &degenerate,
                        std::vector<double> &volume) {
    const std::size_t n = g.corners.size();
    const double eps = 1e-9 * std::max(g.scene_diagonal, 1e-300);
    auto plane_at = [&](std::uint32_t k) {
        const Vector3 a = vector_area(g.polygon(k));
        const Normal3 nk = glm::normalize(a);
        return Plane{nk, glm::dot(nk, g.corners[k][0])};
    };
    auto behind = [&](std::uint32_t a, std::uint32_t b) {  // b's corners on or behind a's plane
        const Plane h = plane_at(a);
        const auto c = g.polygon(b);
        return std::all_of(c.begin(), c.end(), [&](const Point3 &p) { return h.side(p) <= eps; });
    };
    UnionFind parts(n);
    for (const auto &[edge, uses] : edges)
        if (matched(uses) && g.shell[uses[0].patch] < 0 && g.shell[uses[1].patch] < 0 && !degenerate[uses[0].patch] &&
            !degenerate[uses[1].patch] && behind(uses[0].patch, uses[1].patch) && behind(uses[1].patch, uses[0].patch))
            parts.unite(uses[0].patch, uses[1].patch);
    std::map<std::uint32_t, std::vector<std::uint32_t>> components;
    for (std::uint32_t k = 0; k < n; ++k)
        if (g.shell[k] < 0 && !degenerate[k]) components[static_cast<std::uint32_t>(parts.find(k))].push_back(k);
    const PolygonBvh all(g.corners, g.count);
    for (const auto &[root, members] : components) {
        if (members.size() < 2) continue;
        // The boundary: the members' directed edges whose reverse no member has.
        std::set<std::pair<std::uint32_t, std::uint32_t>> directed;
        bool orientable = true;
        for (std::uint32_t k : members)
            for (int m = 0; m < g.count[k]; ++m) orientable &= directed.insert({ids[k][m], ids[k][(m + 1) % g.count[k]]}).second;
        if (!orientable) continue;
        std::map<std::uint32_t, std::uint32_t> next;  // along each cap: the boundary edges reversed
        bool simple = true;
        for (const auto &[a, b] : directed)
            if (!directed.count({b, a})) simple &= next.emplace(b, a).second;
        if (!simple || next.empty()) continue;
        std::vector<Plane> caps;
        double cap_volume = 0;
        const Point3 o = g.corners[root][0];
        bool closable = true;
        while (closable && !next.empty()) {
            std::vector<std::uint32_t> loop{next.begin()->first};
            for (auto it = next.find(loop.back()); it != next.end() && it->second != loop.front(); it = next.find(loop.back())) {
                loop.push_back(it->second);
                if (loop.size() > next.size()) break;
            }
            if (loop.size() < 3 || loop.size() > next.size() || next.at(loop.back()) != loop.front()) {
                closable = false;
                break;
            }
            for (std::uint32_t v : loop) next.erase(v);
            std::vector<Point3> cap;
            for (std::uint32_t v : loop) cap.push_back(points[v]);
            const Vector3 area = vector_area(cap);
            if (!(glm::length(area) > eps * eps)) {
                closable = false;
                break;
            }
            const Normal3 normal = glm::normalize(area);
            const Plane h{normal, glm::dot(normal, cap[0])};
            const bool flat = std::all_of(cap.begin(), cap.end(), [&](const Point3 &p) { return std::abs(h.side(p)) <= eps; });
            const bool lies_in_member = std::any_of(members.begin(), members.end(), [&](std::uint32_t k) {
                const auto c = g.polygon(k);
                return std::all_of(c.begin(), c.end(), [&](const Point3 &p) { return std::abs(h.side(p)) <= eps; });
            });
            if (!flat || lies_in_member || (all.reaches_beyond(h, eps) && all.reaches_beyond({-h.n, -h.d}, eps) && !covered(g, h, cap, eps))) {
                closable = false;
                break;
            }
            caps.push_back(h);
            cap_volume += cone_volume(cap, o);
        }
        if (!closable) continue;
        double v = cap_volume;
        for (std::uint32_t k : members) v += cone_volume(g.polygon(k), o);
        if (!(std::abs(v) > eps * g.scene_diagonal * g.scene_diagonal)) continue;
        const int s = static_cast<int>(volume.size());
        volume.push_back(v);
        g.shell_lo.push_back(g.corners[members[0]][0]), g.shell_hi.push_back(g.corners[members[0]][0]);
        for (std::uint32_t k : members) {
            g.shell[k] = s;
            for (const Point3 &p : g.polygon(k)) g.shell_lo[s] = glm::min(g.shell_lo[s], p), g.shell_hi[s] = glm::max(g.shell_hi[s], p);
        }
        g.shell_caps.push_back(std::move(caps));
    }
}

}  // namespace

void find_shells(PatchGeometry &g) {
    const std::size_t n = g.corners.size();
    g.shell.assign(n, -1);
    g.shell_outward.clear(), g.shell_lo.clear(), g.shell_hi.clear(), g.shell_caps.clear();
    if (n == 0) return;
    std::vector<std::uint8_t> open;  // a degenerate or unmatched edge: the patch is in no shell
    std::vector<Point3> points;
    std::vector<std::array<std::uint32_t, 4>> ids;
    const auto edges = edge_uses(g, nullptr, open, &points, &ids);
    const std::vector<std::uint8_t> degenerate = open;
    UnionFind parts(n);
    for (const auto &[edge, uses] : edges) {
        if (!matched(uses)) {
            for (const EdgeUse &u : uses) open[u.patch] = 1;
            continue;
        }
        parts.unite(uses[0].patch, uses[1].patch);
    }
    // A component is a shell when none of its patches has an unmatched edge.
    std::vector<std::uint8_t> closed(n, 1);
    for (std::uint32_t k = 0; k < n; ++k)
        if (open[k]) closed[parts.find(k)] = 0;
    std::vector<int> index(n, -1);
    std::vector<double> volume;
    for (std::uint32_t k = 0; k < n; ++k) {
        const auto root = static_cast<std::uint32_t>(parts.find(k));
        if (!closed[root]) continue;
        if (index[root] < 0) {
            index[root] = static_cast<int>(volume.size()), volume.push_back(0);
            g.shell_lo.push_back(g.corners[k][0]), g.shell_hi.push_back(g.corners[k][0]);
        }
        g.shell[k] = index[root];
        for (const Point3 &p : g.polygon(k)) g.shell_lo[index[root]] = glm::min(g.shell_lo[index[root]], p), g.shell_hi[index[root]] = glm::max(g.shell_hi[index[root]], p);
        // Signed volume by the divergence theorem, relative to the shell's first corner.
        const Point3 o = g.corners[root][0];
        volume[index[root]] += cone_volume(g.polygon(k), o);
    }
    g.shell_caps.resize(volume.size());
    find_capped_shells(g, edges, points, ids, degenerate, volume);
    g.shell_outward.resize(volume.size());
    for (std::size_t s = 0; s < volume.size(); ++s) g.shell_outward[s] = volume[s] > 0;
}

bool is_enclosed(const PatchGeometry &g, const PatchMesh &mesh) {
    if (mesh.patches.empty() || mesh.radiating_patches != mesh.patches.size()) return false;
    // The walls, the patches that cannot block and have the scene in front of their planes,
    // must close up edge to edge by themselves: a closed surface of them is convex with its
    // normals in, and holds everything else (solids resting on it, which close their own edges,
    // included). The other patches that cannot block face away from the whole scene (a box's
    // foot on the floor, the roof of the tallest building) and see nothing.
    std::vector<std::uint8_t> walls(g.blocks.size());
    for (std::size_t k = 0; k < walls.size(); ++k) walls[k] = !g.blocks[k] && g.scene_in_front[k];
    if (std::count(walls.begin(), walls.end(), 1) < 4) return false;
    std::vector<std::uint8_t> degenerate;
    const auto edges = edge_uses(g, &walls, degenerate);
    if (std::find(degenerate.begin(), degenerate.end(), 1) != degenerate.end()) return false;
    return std::all_of(edges.begin(), edges.end(), [](const auto &e) { return matched(e.second); });
}

void find_convex_shells(PatchGeometry &g, const PatchMesh &mesh) {
    const std::size_t shells = g.shell_outward.size();
    g.shell_planes.assign(shells, {});
    g.solid_corners.assign(shells, {}), g.solid_corner_planes.assign(shells, {});
    std::vector<std::vector<std::uint32_t>> members(shells);
    for (std::uint32_t k = 0; k < g.shell.size(); ++k)
        if (g.shell[k] >= 0) members[g.shell[k]].push_back(k);
    const double eps = 1e-9 * g.scene_diagonal;
    for (std::size_t s = 0; s < shells; ++s) {
        std::vector<Plane> planes;
        bool convex = true;
        std::vector<Plane> own;
        for (std::uint32_t k : members[s]) own.push_back(plane_of(mesh.patches[k]));
        own.insert(own.end(), g.shell_caps[s].begin(), g.shell_caps[s].end());
        for (Plane h : own) {
            if (!g.shell_outward[s]) h = {-h.n, -h.d};
            const bool known = std::any_of(planes.begin(), planes.end(), [&](const Plane &q) {
                return glm::length(q.n - h.n) <= 1e-9 && std::abs(q.d - h.d) <= eps;
            });
            if (known) continue;
            if (planes.size() == PatchGeometry::kMaxShellPlanes) {
                convex = false;
                break;
            }
            planes.push_back(h);
        }
        for (std::size_t m = 0; convex && m < members[s].size(); ++m)
            for (const Point3 &p : g.polygon(members[s][m]))
                if (std::any_of(planes.begin(), planes.end(), [&](const Plane &h) { return h.side(p) > eps; })) convex = false;
        if (!convex) continue;
        g.shell_planes[s] = std::move(planes);
        const std::vector<Plane> &solid = g.shell_planes[s];
        if (!g.shell_outward[s]) continue;
        std::vector<Point3> corners;
        std::vector<std::uint64_t> masks;
        bool small = true;
        for (std::size_t m = 0; small && m < members[s].size(); ++m)
            for (const Point3 &p : g.polygon(members[s][m])) {
                std::uint64_t mask = 0;
                for (std::size_t h = 0; h < solid.size(); ++h)
                    if (std::abs(solid[h].side(p)) <= eps) mask |= std::uint64_t{1} << h;
                if (std::popcount(mask) < 3 || std::any_of(corners.begin(), corners.end(), [&](const Point3 &q) { return glm::length(q - p) <= eps; }))
                    continue;
                if (corners.size() == PatchGeometry::kMaxSolidCorners) {
                    small = false;
                    break;
                }
                corners.push_back(p), masks.push_back(mask);
            }
        if (small && corners.size() >= 4) g.solid_corners[s] = std::move(corners), g.solid_corner_planes[s] = std::move(masks);
    }
}

namespace {

/// Whether patch k lies in plane h: its normal h's (within 1e-9) and its corners within eps of it.
bool lies_in(const PatchGeometry &g, const PatchMesh &mesh, const Plane &h, std::uint32_t k, double eps) {
    if (glm::length(mesh.patches[k].normal - h.n) > 1e-9) return false;
    const auto c = g.polygon(k);
    return std::all_of(c.begin(), c.end(), [&](const Point3 &p) { return std::abs(h.side(p)) <= eps; });
}

}  // namespace

void find_faces(PatchGeometry &g, const PatchMesh &mesh) {
    const std::size_t n = mesh.patches.size();
    g.face.assign(n, -1);
    g.face_patches.clear(), g.face_polygon.clear();
    const double eps = 1e-9 * g.scene_diagonal;
    auto coplanar = [&](std::uint32_t a, std::uint32_t b) { return lies_in(g, mesh, plane_of(mesh.patches[a]), b, eps); };
    // Patches that can block, joined across shared edges where coplanar (of any surface: a
    // View3D model gives every facet its own).
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> edges;
    for (std::uint32_t k = 0; k < n; ++k) {
        if (!g.blocks[k]) continue;
        const Patch &p = mesh.patches[k];
        for (int m = 0, c = p.vertex_count(); m < c; ++m) {
            const std::uint32_t a = p.v[m], b = p.v[(m + 1) % c];
            edges[{std::min(a, b), std::max(a, b)}].push_back(k);
        }
    }
    UnionFind parts(n);
    for (const auto &[edge, patches] : edges)
        if (patches.size() == 2 && coplanar(patches[0], patches[1]))
            parts.unite(patches[0], patches[1]);
    std::map<std::uint32_t, std::vector<std::uint32_t>> components;
    for (std::uint32_t k = 0; k < n; ++k)
        if (g.blocks[k]) components[static_cast<std::uint32_t>(parts.find(k))].push_back(k);
    for (const auto &[root, members] : components) {
        if (members.size() < 2) continue;
        // The boundary: the directed edges whose reverse no member has, chained into one loop.
        std::set<std::pair<std::uint32_t, std::uint32_t>> directed;
        for (std::uint32_t k : members) {
            const Patch &p = mesh.patches[k];
            for (int m = 0, c = p.vertex_count(); m < c; ++m) directed.insert({p.v[m], p.v[(m + 1) % c]});
        }
        std::map<std::uint32_t, std::uint32_t> next;
        bool simple = true;
        for (const auto &[a, b] : directed)
            if (!directed.count({b, a})) simple &= next.emplace(a, b).second;
        if (!simple || next.size() < 3) continue;
        std::vector<std::uint32_t> loop{next.begin()->first};
        while (loop.size() <= next.size()) {
            const auto it = next.find(loop.back());
            if (it == next.end() || it->second == loop.front()) break;
            loop.push_back(it->second);
        }
        if (loop.size() != next.size() || next.at(loop.back()) != loop.front()) continue;
        // Its corners: the loop's points where it turns; it must turn the same way everywhere.
        const Normal3 &normal = mesh.patches[members[0]].normal;
        std::vector<Point3> corners;
        bool convex = true;
        for (std::size_t k = 0; k < loop.size() && convex; ++k) {
            const Point3 &a = mesh.vertices[loop[(k + loop.size() - 1) % loop.size()]], &b = mesh.vertices[loop[k]],
                         &c = mesh.vertices[loop[(k + 1) % loop.size()]];
            const double turn = glm::dot(glm::cross(b - a, c - b), normal);
            if (std::abs(turn) <= 1e-9 * glm::length(b - a) * glm::length(c - b)) continue;  // straight on
            if (turn < 0) convex = false;
            corners.push_back(b);
        }
        if (!convex || corners.size() < 3 || corners.size() > PatchGeometry::kMaxFaceCorners) continue;
        double area = 0;
        for (std::uint32_t k : members) area += mesh.patches[k].area;
        if (std::abs(glm::length(vector_area(corners)) - area) > 1e-9 * area) continue;
        const int f = static_cast<int>(g.face_patches.size());
        for (std::uint32_t k : members) g.face[k] = f;
        g.face_patches.push_back(members);
        g.face_polygon.push_back(std::move(corners));
    }
}

void find_feet(PatchGeometry &g, const PatchMesh &mesh) {
    const std::size_t n = mesh.patches.size();
    g.feet.assign(n, {});
    const double eps = 1e-9 * g.scene_diagonal;
    // By plane, either way round (the normal turned so that its largest component is positive),
    // the patches facing each way apart: a foot faces the other way.
    std::map<std::array<long long, 4>, std::array<std::vector<std::uint32_t>, 2>> planes;
    for (std::uint32_t k = 0; k < n; ++k) {
        Normal3 m = mesh.patches[k].normal;
        const int axis = std::abs(m.x) >= std::abs(m.y) && std::abs(m.x) >= std::abs(m.z) ? 0 : (std::abs(m.y) >= std::abs(m.z) ? 1 : 2);
        const int way = m[axis] < 0;
        if (way) m = -m;
        planes[{std::llround(m.x * 1e6), std::llround(m.y * 1e6), std::llround(m.z * 1e6), std::llround(glm::dot(m, mesh.patches[k].centroid) / (1e3 * eps))}]
              [way]
                  .push_back(k);
    }
    // A foot closes a solid: it is a shell's patch, or lies on the cap of a capped shell (a leg
    // whose bottom is a patch of its own, apart from the shell because the floor shares its
    // edges). A lone panel back to back with patch a is none: a's front sees past it.
    auto thick = [&](std::size_t s) {  // not two panels back to back, a shell with nothing inside
        const Vector3 e = g.shell_hi[s] - g.shell_lo[s];
        return std::min({e.x, e.y, e.z}) > eps;
    };
    auto closes_solid = [&](std::uint32_t b) {
        if (g.shell[b] >= 0) return thick(static_cast<std::size_t>(g.shell[b]));
        const auto c = g.polygon(b);
        for (std::size_t s = 0; s < g.shell_caps.size(); ++s)
            for (const Plane &h : thick(s) ? g.shell_caps[s] : std::vector<Plane>{})
                if (std::all_of(c.begin(), c.end(), [&](const Point3 &p) {
                        return std::abs(h.side(p)) <= eps && glm::all(glm::greaterThanEqual(p, g.shell_lo[s] - eps)) &&
                               glm::all(glm::lessThanEqual(p, g.shell_hi[s] + eps));
                    }))
                    return true;
        return false;
    };
    g.closes_solid.assign(n, 0);
    for (std::uint32_t k = 0; k < n; ++k) g.closes_solid[k] = closes_solid(k);
    for (const auto &[key, ways] : planes)
        for (int way = 0; way < 2; ++way)
            for (std::uint32_t a : ways[way]) {
                const hemisphere::RowPatch patch{g.polygon(a), mesh.patches[a].normal, plane_of(mesh.patches[a]), g.diameter[a], eps};
                for (std::uint32_t b : ways[1 - way])
                    if (g.closes_solid[b] && hemisphere::rests_on(patch, g.polygon(b), mesh.patches[b].normal)) g.feet[a].push_back(b);
            }
}

void find_tiles(PatchGeometry &g, const PatchMesh &mesh) {
    g.tile.assign(mesh.patches.size(), -1);
    g.tile_patches.clear(), g.tile_polygon.clear();
    const double eps = 1e-9 * g.scene_diagonal;
    // Radiating patches by plane, of any surface (normal and offset rounded: coplanar patches
    // that rounding puts apart only make smaller tiles), each checked against the group's first plane.
    std::map<std::array<long long, 4>, std::vector<std::uint32_t>> groups;
    for (std::uint32_t k = 0; k < mesh.radiating_patches; ++k) {
        const Plane h = plane_of(mesh.patches[k]);
        groups[{std::llround(h.n.x * 1e6), std::llround(h.n.y * 1e6), std::llround(h.n.z * 1e6),
                std::llround(h.d / (1e3 * eps))}]
            .push_back(k);
    }
    for (const auto &[key, members] : groups) {
        if (members.size() < 2) continue;
        const Plane h = plane_of(mesh.patches[members[0]]);
        const Frame frame = Frame::from_normal(h.n);
        double width = 0;
        for (std::uint32_t k : members) width = std::max(width, 3 * g.diameter[k]);
        std::map<std::pair<long long, long long>, std::vector<std::uint32_t>> squares;
        for (std::uint32_t k : members) {
            if (!lies_in(g, mesh, h, k, eps)) continue;
            const Vector3 local = frame.to_local(mesh.patches[k].centroid);
            squares[{static_cast<long long>(std::floor(local.x / width)), static_cast<long long>(std::floor(local.y / width))}].push_back(k);
        }
        for (const auto &[square, patches] : squares) {
            if (patches.size() < 2) continue;
            // The patches' bounding rectangle in the plane's frame, 1e-9 of the scene larger:
            // four corners that hold every patch whatever rounding does to its corners' order.
            Point2 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
            for (std::uint32_t k : patches)
                for (const Point3 &p : g.polygon(k)) {
                    const Point2 local(frame.to_local(p));
                    lo = glm::min(lo, local), hi = glm::max(hi, local);
                }
            lo -= Vector2(eps), hi += Vector2(eps);
            auto at = [&](double x, double y) { return Point3(x * frame.s + y * frame.t + h.d * h.n); };
            const int t = static_cast<int>(g.tile_patches.size());
            for (std::uint32_t k : patches) g.tile[k] = t;
            g.tile_patches.push_back(patches);
            g.tile_polygon.push_back({at(lo.x, lo.y), at(hi.x, lo.y), at(hi.x, hi.y), at(lo.x, hi.y)});  // counter-clockwise about h.n
        }
    }
}

Enclosure enclosure_surface(const PatchMesh &mesh, const PatchGeometry &g) {
    if (mesh.patches.empty() || mesh.radiating_patches != mesh.patches.size()) return {};
    const double eps = 1e-9 * g.scene_diagonal;
    std::vector<std::vector<std::uint32_t>> members(g.shell_outward.size());
    for (std::uint32_t k = 0; k < g.shell.size(); ++k)
        if (g.shell[k] >= 0) members[static_cast<std::size_t>(g.shell[k])].push_back(k);
    auto in_front = [&](const Plane &h, std::span<const Point3> points, double offset) {
        return std::all_of(points.begin(), points.end(), [&](const Point3 &p) { return h.side(p) > offset; });
    };
    // The part of a polygon inside a convex solid (its planes' normals out), within `offset`.
    auto inside = [&](std::span<const Point3> polygon, const std::vector<Plane> &solid, double offset) {
        Polygon3 part, next;
        part.n = static_cast<int>(polygon.size());
        std::copy(polygon.begin(), polygon.end(), part.v.begin());
        for (const Plane &h : solid) {
            if (part.n < 3) break;
            clip(part.span(), {-h.n, -h.d}, -offset, next);
            part = next;
        }
        return part;
    };
    for (std::size_t s = 0; s < mesh.surfaces.size(); ++s) {
        const PatchSurface &room = mesh.surfaces[s];
        const std::uint32_t first = room.first_patch, last = room.first_patch + room.patch_count;
        if (room.patch_count == 0) continue;
        const int shell = g.shell[first];
        if (shell < 0 || g.shell_outward[static_cast<std::size_t>(shell)] || members[static_cast<std::size_t>(shell)].size() != room.patch_count) continue;
        bool enclosure = true;
        for (std::uint32_t k = first; enclosure && k < last; ++k) enclosure = g.shell[k] == shell && !g.blocks[k];
        // Each room patch lies outside each solid, apart from it by a plane (one of the solid's
        // with all of the patch's corners in front, or the patch's own with all of the solid's),
        // or the solid rests on it: its points there see only the solid's inside (the solid lies
        // in front of the patch's plane, so what it covers of the patch is one of its faces).
        std::vector<double> covered(room.patch_count, 0.0);
        std::vector<std::vector<std::size_t>> resting(room.patch_count);  // the solids that cover some of each
        auto against = [&](std::size_t t) {
            const std::vector<Plane> &solid = g.shell_planes[t];
            for (std::uint32_t k = first; k < last; ++k) {
                const auto corners = g.polygon(k);
                Point3 lo = corners[0], hi = corners[0];
                for (const Point3 &p : corners) lo = glm::min(lo, p), hi = glm::max(hi, p);
                if (glm::any(glm::lessThan(g.shell_hi[t] + eps, lo)) || glm::any(glm::lessThan(hi + eps, g.shell_lo[t]))) continue;  // boxes apart
                const Plane own = plane_of(mesh.patches[k]);
                if (std::any_of(solid.begin(), solid.end(), [&](const Plane &h) { return in_front(h, corners, eps); }) ||
                    std::all_of(members[t].begin(), members[t].end(), [&](std::uint32_t m) { return in_front(own, g.polygon(m), eps); }))
                    continue;
                const Polygon3 part = inside(corners, solid, eps);
                if (part.n >= 3) covered[k - first] += warp::polygon_area(part.span()), resting[k - first].push_back(t);
            }
        };
        std::vector<std::uint8_t> solid_checked(g.shell_outward.size(), 0);
        for (std::uint32_t k = 0; enclosure && k < mesh.patches.size(); ++k) {
            if (k >= first && k < last) continue;
            const int t = g.shell[k];
            if (t >= 0 && g.shell_outward[static_cast<std::size_t>(t)] && !g.shell_planes[static_cast<std::size_t>(t)].empty()) {
                if (!solid_checked[static_cast<std::size_t>(t)]) against(static_cast<std::size_t>(t)), solid_checked[static_cast<std::size_t>(t)] = 1;
                continue;
            }
            // Not a solid's: it must not block, and face into the room (a ray could meet its back otherwise).
            const Plane h = plane_of(mesh.patches[k]);
            enclosure = !g.blocks[k];
            for (std::uint32_t r = first; enclosure && r < last; ++r)
                for (const Point3 &p : g.polygon(r))
                    if (h.side(p) < -eps) enclosure = false;
        }
        // Two solids that cover the same part of a patch (they overlap) would count it twice.
        // (Footprints that only touch share a strip of the eps bands, at most 2 eps wide.)
        for (std::uint32_t k = first; enclosure && k < last; ++k) {
            const auto corners = g.polygon(k);
            double perimeter = 0;
            for (std::size_t c = 0; c < corners.size(); ++c) perimeter += glm::length(corners[(c + 1) % corners.size()] - corners[c]);
            for (std::size_t a = 0; enclosure && a < resting[k - first].size(); ++a)
                for (std::size_t b = a + 1; enclosure && b < resting[k - first].size(); ++b) {
                    const Polygon3 part = inside(inside(corners, g.shell_planes[resting[k - first][a]], eps).span(),
                                                 g.shell_planes[resting[k - first][b]], eps);
                    if (part.n >= 3 && warp::polygon_area(part.span()) > 4 * eps * perimeter) enclosure = false;
                }
        }
        if (!enclosure) continue;
        double uncovered = 0;
        for (std::uint32_t k = first; k < last; ++k) uncovered += std::max(0.0, mesh.patches[k].area - covered[k - first]);
        return {static_cast<int>(s), uncovered / room.area};
    }
    return {};
}

bool faces_each_other(const PatchMesh &mesh, const PatchGeometry &g, std::uint32_t i, std::uint32_t j) {
    if (i == j) return false;
    const Patch &pi = mesh.patches[i], &pj = mesh.patches[j];
    const double tol = 1e-12 * (g.diameter[i] + g.diameter[j]);
    bool j_in_front = false, i_in_front = false;
    for (const Point3 &p : g.polygon(j)) j_in_front |= glm::dot(p - pi.centroid, pi.normal) > tol;
    for (const Point3 &p : g.polygon(i)) i_in_front |= glm::dot(p - pj.centroid, pj.normal) > tol;
    return j_in_front && i_in_front;
}

}  // namespace lambert::formfactor
