#include "meshing/cgal_remesh.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <list>
#include <stdexcept>

namespace lambert {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct FaceInfo {
    int nesting_level = -1;
    bool in_domain() const { return nesting_level % 2 == 1; }
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Fbb = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbb>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using Mesh = CGAL::Surface_mesh<K::Point_3>;

// Nesting levels by flood fill across constrained edges: odd levels are inside the domain
// (the classic CGAL polygon-with-holes marking).
void mark_domains(CDT &cdt) {
    for (auto f : cdt.all_face_handles()) f->info().nesting_level = -1;
    std::list<CDT::Edge> border;
    auto flood = [&](CDT::Face_handle start, int level) {
        std::list<CDT::Face_handle> queue{start};
        while (!queue.empty()) {
            CDT::Face_handle fh = queue.front();
            queue.pop_front();
            if (fh->info().nesting_level != -1) continue;
            fh->info().nesting_level = level;
            for (int i = 0; i < 3; ++i) {
                CDT::Edge e(fh, i);
                CDT::Face_handle n = fh->neighbor(i);
                if (n->info().nesting_level == -1) {
                    if (cdt.is_constrained(e)) border.push_back(e);
                    else queue.push_back(n);
                }
            }
        }
    };
    flood(cdt.infinite_face(), 0);
    while (!border.empty()) {
        CDT::Edge e = border.front();
        border.pop_front();
        CDT::Face_handle n = e.first->neighbor(e.second);
        if (n->info().nesting_level == -1) flood(n, e.first->info().nesting_level + 1);
    }
}
// Whether two of the points lie farther apart than `length`: by their bounding box where that
// decides it (diameter ≤ box diagonal ≤ √2 · diameter), by pairs only in between (all pairs
// took seconds for a disk of 10⁵ segments).
bool wider_than(const std::vector<Point2> &points, double length) {
    Point2 lo = points[0], hi = points[0];
    for (const Point2 &p : points) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    const double box = glm::length(hi - lo);
    if (box <= length) return false;
    if (box > std::sqrt(2.0) * length) return true;
    for (const Point2 &a : points)
        for (const Point2 &b : points)
            if (glm::dot(a - b, a - b) > length * length) return true;
    return false;
}
}  // namespace

PlanarTriangulation triangulate_planar_domain(const std::vector<std::vector<Point2>> &loops, double max_edge) {
    CDT cdt;
    std::vector<Point2> boundary;
    for (const auto &loop : loops) {
        std::vector<CDT::Vertex_handle> handles;
        for (const Point2 &p : loop) {
            CDT::Vertex_handle vh = cdt.insert(K::Point_2(p.x, p.y));
            vh->info() = static_cast<int>(boundary.size());
            boundary.push_back(p);
            handles.push_back(vh);
        }
        for (std::size_t k = 0; k < handles.size(); ++k) cdt.insert_constraint(handles[k], handles[(k + 1) % handles.size()]);
    }
    if (cdt.number_of_vertices() != boundary.size())
        throw std::runtime_error("triangulation merged boundary points (the boundary touches itself)");
    mark_domains(cdt);

    Mesh mesh;
    auto original = mesh.add_property_map<Mesh::Vertex_index, int>("v:original", -1).first;
    std::vector<Mesh::Vertex_index> vertex_of(boundary.size());
    for (std::size_t k = 0; k < boundary.size(); ++k) {
        vertex_of[k] = mesh.add_vertex(K::Point_3(boundary[k].x, boundary[k].y, 0.0));
        original[vertex_of[k]] = static_cast<int>(k);
    }
    for (auto f : cdt.finite_face_handles()) {
        if (!f->info().in_domain()) continue;
        const auto fi = mesh.add_face(vertex_of[f->vertex(0)->info()], vertex_of[f->vertex(1)->info()],
                                      vertex_of[f->vertex(2)->info()]);
        if (fi == Mesh::null_face()) throw std::runtime_error("triangulation is not a manifold domain");
    }

    // Isotropic remeshing keeps edges within [4/5, 4/3] of its target: aim at ¾ of the longest
    // edge allowed, then split whatever is still longer (interior edges only: the boundary
    // edges are no longer than that already). A domain smaller than max_edge keeps its
    // constrained Delaunay triangulation.
    if (wider_than(boundary, max_edge)) {
        namespace PMP = CGAL::Polygon_mesh_processing;
        PMP::isotropic_remeshing(faces(mesh), 0.75 * max_edge, mesh,
                                 PMP::parameters::number_of_iterations(3).protect_constraints(true));
        mesh.collect_garbage();
        PMP::split_long_edges(edges(mesh), max_edge, mesh);
        mesh.collect_garbage();
    }

    PlanarTriangulation out;
    out.points = boundary;
    std::vector<int> index_of(mesh.number_of_vertices(), -1);
    int kept_boundary = 0;
    for (auto v : mesh.vertices()) {
        if (original[v] >= 0) {
            index_of[v.idx()] = original[v];
            ++kept_boundary;
        } else {
            const auto &p = mesh.point(v);
            index_of[v.idx()] = static_cast<int>(out.points.size());
            out.points.push_back({p.x(), p.y()});
        }
    }
    if (kept_boundary != static_cast<int>(boundary.size()))
        throw std::runtime_error("remeshing removed boundary points");
    for (auto f : mesh.faces()) {
        std::array<int, 3> tri{};
        int k = 0;
        for (auto v : vertices_around_face(mesh.halfedge(f), mesh)) tri[k++] = index_of[v.idx()];
        out.triangles.push_back(tri);
    }
    return out;
}

}  // namespace lambert
