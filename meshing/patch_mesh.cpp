// Subdivision of a scene into a conforming patch mesh.
//
// 1. Weld: the vertices of all faces of all surfaces are merged when closer than
//    ε = 1e-9 × the scene's bounding-box diagonal, so surfaces that meet share vertex ids.
// 2. T-junctions: a welded vertex that lies on another face's edge is inserted into that edge,
//    so both faces see the same boundary.
// 3. Divisions: every boundary segment (pair of welded vertices) gets a number of divisions;
//    a grid quad ties its opposite sides together (union-find), and a tied class gets
//    max ⌈length / h⌉ over its members. Points on a segment depend only on the segment, so the
//    two faces beside it create the same vertices.
// 4. Faces: grid quads become n × m bilinear grids of quads; every other face becomes
//    triangles (CGAL, cgal_remesh.h) with its subdivided boundary kept exactly.
#include "meshing/patch_mesh.h"

#include "core/error.h"
#include "core/csv.h"
#include "core/frame.h"
#include "core/memory.h"
#include "core/output_file.h"
#include "core/progress.h"
#include "core/interrupt.h"
#include "core/weld.h"
#include "meshing/cgal_remesh.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace lambert {

std::span<const Point3> PatchMesh::corners(std::uint32_t patch, std::array<Point3, 4> &storage) const {
    const Patch &p = patches[patch];
    const int n = p.vertex_count();
    for (int k = 0; k < n; ++k) storage[k] = vertices[p.v[k]];
    return {storage.data(), static_cast<std::size_t>(n)};
}

std::vector<std::array<std::uint32_t, 4>> PatchMesh::index_quads() const {
    std::vector<std::array<std::uint32_t, 4>> out(patches.size());
    for (std::size_t i = 0; i < patches.size(); ++i) out[i] = patches[i].v;
    return out;
}

namespace {

struct Face {
    std::uint32_t surface;
    std::vector<std::vector<std::uint32_t>> loops;  // loops[0] outer, then holes
    Normal3 normal;
    std::string where;
};

std::uint64_t segment_key(std::uint32_t a, std::uint32_t b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
}

/// Inserts into each loop edge the welded vertices that lie on it (T-junction removal).
void split_edges_at_vertices(std::vector<Face> &faces, const std::vector<Point3> &points, double eps) {
    if (points.empty()) return;
    Point3 lo(1e300), hi(-1e300);
    for (const Point3 &p : points) lo = glm::min(lo, p), hi = glm::max(hi, p);
    double total_edge = 0;
    std::size_t n_edges = 0;
    for (const Face &f : faces)
        for (const auto &loop : f.loops)
            for (std::size_t k = 0; k < loop.size(); ++k, ++n_edges)
                total_edge += glm::length(points[loop[(k + 1) % loop.size()]] - points[loop[k]]);
    const double diag = glm::length(hi - lo);
    const double cell = std::max({total_edge / std::max<std::size_t>(n_edges, 1), diag / std::cbrt(static_cast<double>(points.size())), 1e-300});
    std::unordered_map<GridCell, std::vector<std::uint32_t>, GridCellHash> grid;
    auto key = [&](const Point3 &p) {
        return GridCell{static_cast<std::int64_t>(std::floor((p.x - lo.x) / cell)),
                       static_cast<std::int64_t>(std::floor((p.y - lo.y) / cell)),
                       static_cast<std::int64_t>(std::floor((p.z - lo.z) / cell))};
    };
    for (std::uint32_t id = 0; id < points.size(); ++id) grid[key(points[id])].push_back(id);

    std::vector<std::pair<double, std::uint32_t>> on_edge;
    for (Face &f : faces)
        for (auto &loop : f.loops) {
            std::vector<std::uint32_t> out;
            for (std::size_t k = 0; k < loop.size(); ++k) {
                const std::uint32_t a = loop[k], b = loop[(k + 1) % loop.size()];
                const Point3 &pa = points[a], &pb = points[b];
                const Vector3 d = pb - pa;
                const double len2 = glm::dot(d, d);
                out.push_back(a);
                on_edge.clear();
                auto consider = [&](std::uint32_t c) {
                    if (c == a || c == b) return;
                    const double t = glm::dot(points[c] - pa, d) / len2;
                    if (t <= 0 || t >= 1) return;
                    if (glm::length(pa + t * d - points[c]) <= eps) on_edge.push_back({t, c});
                };
                const GridCell c0 = key(glm::min(pa, pb) - Vector3(eps)), c1 = key(glm::max(pa, pb) + Vector3(eps));
                const double cells = double(c1.x - c0.x + 1) * double(c1.y - c0.y + 1) * double(c1.z - c0.z + 1);
                if (cells > 4.0 * points.size()) {
                    for (std::uint32_t c = 0; c < points.size(); ++c) consider(c);
                } else {
                    for (std::int64_t x = c0.x; x <= c1.x; ++x)
                        for (std::int64_t y = c0.y; y <= c1.y; ++y)
                            for (std::int64_t z = c0.z; z <= c1.z; ++z)
                                if (const auto it = grid.find({x, y, z}); it != grid.end())
                                    for (std::uint32_t c : it->second) consider(c);
                }
                std::sort(on_edge.begin(), on_edge.end());
                for (const auto &[t, c] : on_edge) out.push_back(c);
            }
            loop = std::move(out);
        }
}

bool is_grid_quad(const Face &f, const std::vector<Point3> &points) {
    if (f.loops.size() != 1 || f.loops[0].size() != 4) return false;
    const auto &l = f.loops[0];
    double side[4];
    for (int k = 0; k < 4; ++k) {
        const Vector3 e0 = points[l[(k + 1) % 4]] - points[l[k]];
        const Vector3 e1 = points[l[(k + 2) % 4]] - points[l[(k + 1) % 4]];
        if (glm::dot(glm::cross(e0, e1), f.normal) <= 0) return false;  // not strictly convex
        side[k] = glm::length(e0);
    }
    // Close enough to a parallelogram that a bilinear grid stays well shaped.
    return side[0] <= 2 * side[2] && side[2] <= 2 * side[0] && side[1] <= 2 * side[3] && side[3] <= 2 * side[1];
}

class MeshBuilder {
  public:
    MeshBuilder(const Scene &scene, double h) : h_(h) {
        Point3 lo(1e300), hi(-1e300);
        for (const Surface &s : scene.surfaces)
            for (const Polygon &p : s.faces)
                for (const Point3 &q : p.outer) lo = glm::min(lo, q), hi = glm::max(hi, q);
        eps_ = 1e-9 * glm::length(hi - lo);
        VertexWelder welder(mesh_.vertices, lo, eps_);
        for (std::uint32_t s = 0; s < scene.surfaces.size(); ++s) {
            const Surface &surface = scene.surfaces[s];
            mesh_.surfaces.push_back({surface.name, surface.material, surface.velocity, surface.obstruction_only, 0, 0, 0});
            for (std::size_t k = 0; k < surface.faces.size(); ++k) {
                const Polygon &poly = surface.faces[k];
                Face f;
                f.surface = s;
                f.where = surface.faces.size() == 1 ? surface.where : surface.where + " (face " + std::to_string(k) + ")";
                f.normal = glm::normalize(vector_area(poly.outer));
                auto add_loop = [&](const std::vector<Point3> &loop) {
                    std::vector<std::uint32_t> ids;
                    for (const Point3 &p : loop) {
                        const std::uint32_t id = welder.add(p);
                        if (ids.empty() || ids.back() != id) ids.push_back(id);
                    }
                    while (ids.size() > 1 && ids.front() == ids.back()) ids.pop_back();
                    if (ids.size() < 3) throw InputError(f.where, "face collapses when vertices closer than " + std::to_string(eps_) + " are merged");
                    f.loops.push_back(std::move(ids));
                };
                add_loop(poly.outer);
                for (const auto &hole : poly.holes) add_loop(hole);
                faces_.push_back(std::move(f));
            }
        }
        split_edges_at_vertices(faces_, mesh_.vertices, eps_);
        assign_divisions();
        // Patches of radiating surfaces first, obstruction-only ones after them, so that the
        // first radiating_patches ids index the form-factor matrix.
        Progress progress("meshing", faces_.size());
        for (const bool obstructions : {false, true}) {
            for (const Face &f : faces_) {
                PatchSurface &surface = mesh_.surfaces[f.surface];
                if (surface.obstruction_only != obstructions) continue;
                check_interrupt();
                progress.advance();
                if (surface.patch_count == 0) surface.first_patch = static_cast<std::uint32_t>(mesh_.patches.size());
                const std::size_t before = mesh_.patches.size();
                if (is_grid_quad(f, mesh_.vertices)) mesh_grid_quad(f);
                else mesh_triangles(f);
                surface.patch_count += static_cast<std::uint32_t>(mesh_.patches.size() - before);
            }
            if (!obstructions) mesh_.radiating_patches = static_cast<std::uint32_t>(mesh_.patches.size());
        }
        progress.finish();
        for (Patch &p : mesh_.patches) {
            finish_patch(p);
            mesh_.surfaces[p.surface].area += p.area;
        }
        mesh_.max_edge = h_;
    }

    PatchMesh take() { return std::move(mesh_); }

  private:
    std::size_t segment_class(std::uint32_t a, std::uint32_t b) {
        const auto [it, inserted] = segment_index_.emplace(segment_key(a, b), 0);
        if (inserted) it->second = classes_.add();
        return it->second;
    }

    void assign_divisions() {
        for (const Face &f : faces_)
            for (const auto &loop : f.loops)
                for (std::size_t k = 0; k < loop.size(); ++k) segment_class(loop[k], loop[(k + 1) % loop.size()]);
        for (const Face &f : faces_) {
            if (!is_grid_quad(f, mesh_.vertices)) continue;
            const auto &l = f.loops[0];
            classes_.unite(segment_class(l[0], l[1]), segment_class(l[2], l[3]));
            classes_.unite(segment_class(l[1], l[2]), segment_class(l[3], l[0]));
        }
        std::unordered_map<std::size_t, int> divisions;
        for (const auto &[key, index] : segment_index_) {
            const Point3 &a = mesh_.vertices[key >> 32], &b = mesh_.vertices[key & 0xffffffffu];
            const int n = std::max(1, static_cast<int>(std::ceil(glm::length(b - a) / h_ * (1 - 1e-12))));
            int &d = divisions[classes_.find(index)];
            d = std::max(d, n);
        }
        // Points along each segment, from its lower to its higher vertex id.
        for (const auto &[key, index] : segment_index_) {
            const auto lo = static_cast<std::uint32_t>(key >> 32), hi = static_cast<std::uint32_t>(key & 0xffffffffu);
            const int n = divisions[classes_.find(index)];
            std::vector<std::uint32_t> ids{lo};
            for (int k = 1; k < n; ++k) {
                ids.push_back(static_cast<std::uint32_t>(mesh_.vertices.size()));
                mesh_.vertices.push_back(mesh_.vertices[lo] + (static_cast<double>(k) / n) * (mesh_.vertices[hi] - mesh_.vertices[lo]));
            }
            ids.push_back(hi);
            segment_points_[key] = std::move(ids);
        }
    }

    /// The vertex ids along a → b, both ends included.
    std::vector<std::uint32_t> side(std::uint32_t a, std::uint32_t b) const {
        std::vector<std::uint32_t> ids = segment_points_.at(segment_key(a, b));
        if (a > b) std::reverse(ids.begin(), ids.end());
        return ids;
    }

    void add_patch(std::uint32_t surface, std::array<std::uint32_t, 4> v) {
        Patch p;
        p.v = v;
        p.surface = surface;
        mesh_.patches.push_back(p);
    }

    void mesh_grid_quad(const Face &f) {
        const auto &c = f.loops[0];
        const auto s0 = side(c[0], c[1]), s1 = side(c[1], c[2]), s2 = side(c[2], c[3]), s3 = side(c[3], c[0]);
        const int n = static_cast<int>(s0.size()) - 1, m = static_cast<int>(s1.size()) - 1;
        if (static_cast<int>(s2.size()) - 1 != n || static_cast<int>(s3.size()) - 1 != m)
            throw std::logic_error("grid quad with unequal opposite divisions");
        // Copies: the vertex array grows below.
        const Point3 p0 = mesh_.vertices[c[0]], p1 = mesh_.vertices[c[1]], p2 = mesh_.vertices[c[2]], p3 = mesh_.vertices[c[3]];
        std::vector<std::uint32_t> grid(static_cast<std::size_t>(n + 1) * (m + 1));
        auto at = [&](int i, int j) -> std::uint32_t & { return grid[static_cast<std::size_t>(j) * (n + 1) + i]; };
        for (int i = 0; i <= n; ++i) at(i, 0) = s0[i], at(i, m) = s2[n - i];
        for (int j = 0; j <= m; ++j) at(n, j) = s1[j], at(0, j) = s3[m - j];
        for (int j = 1; j < m; ++j)
            for (int i = 1; i < n; ++i) {
                const double u = static_cast<double>(i) / n, v = static_cast<double>(j) / m;
                at(i, j) = static_cast<std::uint32_t>(mesh_.vertices.size());
                mesh_.vertices.push_back((1 - u) * (1 - v) * p0 + u * (1 - v) * p1 + u * v * p2 + (1 - u) * v * p3);
            }
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < n; ++i) add_patch(f.surface, {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
    }

    void mesh_triangles(const Face &f) {
        std::vector<std::vector<std::uint32_t>> loops;
        for (const auto &loop : f.loops) {
            std::vector<std::uint32_t> ids;
            for (std::size_t k = 0; k < loop.size(); ++k) {
                const auto s = side(loop[k], loop[(k + 1) % loop.size()]);
                ids.insert(ids.end(), s.begin(), s.end() - 1);
            }
            loops.push_back(std::move(ids));
        }
        if (loops.size() == 1 && loops[0].size() == 3) {  // an undivided triangle is its own patch
            add_patch(f.surface, {loops[0][0], loops[0][1], loops[0][2], loops[0][2]});
            return;
        }
        const Frame frame = Frame::from_normal(f.normal);
        const Point3 origin = mesh_.vertices[loops[0][0]];
        std::vector<std::vector<Point2>> loops2d;
        std::vector<std::uint32_t> boundary_ids;
        for (const auto &loop : loops) {
            std::vector<Point2> l2;
            for (std::uint32_t id : loop) {
                const Vector3 q = frame.to_local(mesh_.vertices[id] - origin);
                l2.push_back({q.x, q.y});
                boundary_ids.push_back(id);
            }
            loops2d.push_back(std::move(l2));
        }
        PlanarTriangulation tri;
        try {
            tri = triangulate_planar_domain(loops2d, h_);
        } catch (const std::exception &e) {
            throw InputError(f.where, std::string("cannot triangulate the face: ") + e.what());
        }
        std::vector<std::uint32_t> id_of(tri.points.size());
        for (std::size_t k = 0; k < tri.points.size(); ++k) {
            if (k < boundary_ids.size()) {
                id_of[k] = boundary_ids[k];
            } else {
                id_of[k] = static_cast<std::uint32_t>(mesh_.vertices.size());
                const Point2 &q = tri.points[k];
                mesh_.vertices.push_back(origin + q.x * frame.s + q.y * frame.t);
            }
        }
        for (const auto &t : tri.triangles) add_patch(f.surface, {id_of[t[0]], id_of[t[1]], id_of[t[2]], id_of[t[2]]});
    }

    void finish_patch(Patch &p) const {
        const Point3 &a = mesh_.vertices[p.v[0]], &b = mesh_.vertices[p.v[1]], &c = mesh_.vertices[p.v[2]];
        const Vector3 n1 = 0.5 * glm::cross(b - a, c - a);
        const double a1 = glm::length(n1);
        Vector3 va = n1;
        Point3 weighted = a1 * (a + b + c) / 3.0;
        double total = a1;
        if (!p.is_triangle()) {
            const Point3 &d = mesh_.vertices[p.v[3]];
            const Vector3 n2 = 0.5 * glm::cross(c - a, d - a);
            const double a2 = glm::length(n2);
            va += n2;
            weighted += a2 * (a + c + d) / 3.0;
            total += a2;
        }
        p.area = glm::length(va);
        p.normal = va / p.area;
        p.centroid = weighted / total;
    }

    double h_, eps_ = 0;
    PatchMesh mesh_;
    std::vector<Face> faces_;
    UnionFind classes_;
    std::unordered_map<std::uint64_t, std::size_t> segment_index_;
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> segment_points_;
};

double total_area(const Scene &scene) {
    double a = 0;
    for (const Surface &s : scene.surfaces)
        for (const Polygon &p : s.faces) a += p.area();
    return a;
}

/// Before meshing: stops where the patches the flags ask for cannot be held (a --max-edge typo
/// on a scene in mm asks for 10¹¹ or more), from A / h² per face (a lower estimate: quads of side h;
/// triangles are about twice as many).
void check_patch_count(const Scene &scene, const MeshingOptions &options) {
    double patches = 0;
    std::string asked;
    if (options.max_edge > 0 && std::isfinite(options.max_edge)) {
        const double h2 = options.max_edge * options.max_edge;
        for (const Surface &s : scene.surfaces)
            for (const Polygon &p : s.faces) patches += std::max(1.0, p.area() / h2);
        std::ostringstream os;
        os << "--max-edge " << options.max_edge << " (" << scene.length_unit << ")";
        asked = os.str();
    } else if (options.max_edge <= 0 && options.target_patches > 0) {
        patches = options.target_patches;
        asked = "--patches " + std::to_string(options.target_patches);
    } else {
        return;
    }
    const std::size_t budget = memory_budget(options.max_memory);
    const double bytes = patches * kBytesPerPatch;
    if (!(bytes <= double(budget))) {
        std::ostringstream os;
        os.precision(3);
        os << scene.source << ": " << asked << " asks for about " << patches << " patches, at least " << format_bytes(bytes)
           << " for the patches and their ray scene alone, more than the " << format_bytes(double(budget))
           << " budget (expected a larger --max-edge, fewer --patches, or a larger --max-memory where the command has it)";
        throw ResourceError(os.str());
    }
}

}  // namespace

PatchMesh mesh_scene(const Scene &scene, const MeshingOptions &options) {
    check_patch_count(scene, options);
    if (options.max_edge > 0) return MeshBuilder(scene, options.max_edge).take();
    if (options.target_patches <= 0) throw InputError(scene.source, "give --max-edge H > 0 or --patches N > 0");
    // Quads of side h cover area A with about A/h² patches; refine h from the count reached.
    const double target = options.target_patches;
    double h = std::sqrt(total_area(scene) / target);
    PatchMesh best = MeshBuilder(scene, h).take();
    for (int iteration = 0; iteration < 6; ++iteration) {
        const double count = static_cast<double>(best.patches.size());
        if (std::abs(count - target) <= 0.05 * target) break;
        h *= std::sqrt(count / target);
        PatchMesh next = MeshBuilder(scene, h).take();
        if (std::abs(double(next.patches.size()) - target) < std::abs(count - target)) best = std::move(next);
    }
    return best;
}

void write_patches_ply(const std::filesystem::path &path, const PatchMesh &mesh) {
    OutputFile out(path);
    {
        std::ofstream os(out.temp_path(), std::ios::binary);
        os << "ply\nformat binary_little_endian 1.0\ncomment Lambert patch mesh\n";
        for (std::size_t s = 0; s < mesh.surfaces.size(); ++s) os << "comment surface " << s << " " << mesh.surfaces[s].name << "\n";
        os << "element vertex " << mesh.vertices.size() << "\nproperty double x\nproperty double y\nproperty double z\n";
        os << "element face " << mesh.patches.size() << "\nproperty list uchar int vertex_indices\n";
        os << "property int surface\nproperty double area\nend_header\n";
        auto put = [&os](const auto &value) { os.write(reinterpret_cast<const char *>(&value), sizeof value); };
        for (const Point3 &v : mesh.vertices) put(v.x), put(v.y), put(v.z);
        for (const Patch &p : mesh.patches) {
            const auto n = static_cast<unsigned char>(p.vertex_count());
            put(n);
            for (int k = 0; k < n; ++k) put(static_cast<std::int32_t>(p.v[k]));
            put(static_cast<std::int32_t>(p.surface));
            put(p.area);
        }
        os.flush();
        if (!os) throw InputError(path.string(), "cannot write");
    }
    out.commit();
}

void write_patches_csv(const std::filesystem::path &path, const PatchMesh &mesh, const std::string &columns,
                       const std::function<std::string(std::size_t)> &values) {
    std::ostringstream os;
    os.precision(17);
    os << "id,surface,area,cx,cy,cz,nx,ny,nz" << columns << "\n";
    for (std::size_t i = 0; i < mesh.patches.size(); ++i) {
        const Patch &p = mesh.patches[i];
        os << i << "," << csv_field(mesh.surfaces[p.surface].name) << "," << p.area << "," << p.centroid.x << "," << p.centroid.y << ","
           << p.centroid.z << "," << p.normal.x << "," << p.normal.y << "," << p.normal.z << (values ? values(i) : std::string()) << "\n";
    }
    write_text_file(path, os.str());
}

}  // namespace lambert
