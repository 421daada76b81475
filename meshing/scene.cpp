#include "meshing/scene.h"

#include "core/error.h"
#include "meshing/validate.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace lambert {

bool Scene::has_emitter() const {
    return std::any_of(surfaces.begin(), surfaces.end(), [](const Surface &s) { return s.material.is_emitter(); });
}

const Surface *Scene::find_surface(std::string_view surface_name) const {
    for (const Surface &s : surfaces)
        if (s.name == surface_name) return &s;
    return nullptr;
}

std::string read_text_file(const std::filesystem::path &path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw InputError(path.string(), "no such file");
    if (std::filesystem::is_directory(path, ec)) throw InputError(path.string(), "is a directory (expected a file)");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path.string(), "cannot open file");
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

namespace {
struct DoubleTraits : OpenMesh::DefaultTraits {
    using Point = OpenMesh::Vec3d;
};
using ReadMesh = OpenMesh::PolyMesh_ArrayKernelT<DoubleTraits>;

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return std::tolower(ch); });
    return s;
}

}  // namespace

std::vector<Polygon> load_mesh_faces(const std::filesystem::path &path) {
    const std::string ext = lower(path.extension().string());
    if (ext != ".ply" && ext != ".off" && ext != ".stl" && ext != ".obj")
        throw InputError(path.string(), "unknown mesh extension '" + ext + "' (expected .ply, .off, .stl or .obj)");
    if (ext == ".ply" || ext == ".off" || ext == ".obj") {  // our readers: each reads the file once and reports a missing one
        std::error_code ec;
        if (std::filesystem::is_regular_file(path, ec) && std::filesystem::file_size(path, ec) == 0)
            throw InputError(path.string(), "empty file (expected a mesh)");
        return ext == ".ply" ? load_ply_faces(path) : ext == ".off" ? load_off_faces(path) : load_obj_faces(path);
    }
    const std::string bytes = read_text_file(path);  // also checks that it exists
    if (bytes.empty()) throw InputError(path.string(), "empty file (expected a mesh)");
    ReadMesh mesh;
    OpenMesh::IO::Options options;
    omerr().disable();
    omlog().disable();
    const bool ok = OpenMesh::IO::read_mesh(mesh, path.string(), options);
    if (!ok || mesh.n_faces() == 0)
        throw InputError(path.string(), std::string(ok ? "no faces" : "cannot read") + " (expected a valid " +
                                            ext.substr(1) + " mesh with faces)");
    std::vector<Polygon> faces;
    faces.reserve(mesh.n_faces());
    for (const auto f : mesh.faces()) {
        Polygon p;
        for (const auto v : mesh.fv_range(f)) {
            const auto &q = mesh.point(v);
            p.outer.push_back({q[0], q[1], q[2]});
        }
        validate_polygon(p, path.string() + ": face " + std::to_string(f.idx()));
        faces.push_back(std::move(p));
    }
    return faces;
}

Scene load_scene(const std::string &name_or_path) {
    if (const auto text = builtin_scene_text(name_or_path)) {
        Scene s = parse_scene_json(*text, "builtin:" + name_or_path, ".");
        s.source = "builtin:" + name_or_path;
        return s;
    }
    const std::filesystem::path path(name_or_path);
    const std::string ext = lower(path.extension().string());
    if (ext == ".json") return parse_scene_json(read_text_file(path), path.string(), path.parent_path());
    if (ext == ".obj") return load_obj_scene(path);
    if (ext == ".vs3") return load_vs3_scene(path);
    if (ext == ".ply" || ext == ".off" || ext == ".stl") {
        Scene scene;
        scene.source = path.string();
        scene.name = path.stem().string();
        Surface s;
        s.name = scene.name;
        s.where = path.string();
        s.material.rho = RGB(0.5);
        s.faces = load_mesh_faces(path);
        scene.surfaces.push_back(std::move(s));
        validate_scene(scene);
        return scene;
    }
    if (!std::filesystem::exists(path)) {
        std::string names;
        for (const std::string &n : builtin_scene_names()) names += (names.empty() ? "" : ", ") + n;
        throw InputError(name_or_path, "no such file or built-in scene (built-ins: " + names + ")");
    }
    throw InputError(path.string(), "unknown scene extension '" + ext + "' (expected .json, .obj, .vs3, .ply, .off or .stl)");
}

}  // namespace lambert
