// Wavefront OBJ + MTL as a scene: each `o`/`g` group is a surface (a group whose faces use
// several materials becomes one surface per material, named "group.material"); Kd is ρ, Ke
// is E (W/m²), Ks is ρ_s and Ns the Phong exponent. Read line by line so that every error names
// its line. Statements that carry nothing Lambert uses (vt, vn, s, l, map_Kd, ...) are skipped.
#include "core/error.h"
#include "meshing/scene.h"
#include "meshing/text_records.h"
#include "meshing/validate.h"

#include <cstdio>
#include <map>
#include <set>
#include <sstream>

namespace lambert {

namespace {

RGB read_rgb(std::istringstream &in, const std::string &where, const std::string &keyword) {
    RGB c;
    if (!(in >> c.x)) throw InputError(where, "expected 1 or 3 numbers after '" + keyword + "'");
    if (!(in >> c.y)) return RGB(c.x);
    if (!(in >> c.z)) throw InputError(where, "expected 1 or 3 numbers after '" + keyword + "'");
    return c;
}

void warn_once(std::set<std::string> &warned, const std::string &where, const std::string &keyword) {
    if (warned.insert(keyword).second)
        std::fprintf(stderr, "%s: warning: skipping '%s' statements (not used by Lambert)\n", where.c_str(), keyword.c_str());
}

std::map<std::string, Material> load_mtl(const std::filesystem::path &path) {
    TextRecords records(path, '#', "a text MTL file", /*allow_empty=*/true);
    static const std::set<std::string> skipped{"Ka", "d", "Tr", "illum", "Ni", "Tf", "map_Kd", "map_Ka", "map_Ks",
                                               "map_Ns", "map_d", "map_Ke", "map_Bump", "map_bump", "bump", "disp",
                                               "decal", "refl", "Pr", "Pm", "Ps", "Pc", "Pcr", "aniso", "anisor", "norm",
                                               "map_Pr", "map_Pm", "sharpness"};
    std::map<std::string, Material> materials;
    std::map<std::string, std::string> material_line;
    std::set<std::string> warned;
    std::string current;
    while (records.next()) {
        const std::string where = records.where();
        const std::string &kw = records.keyword();
        std::istringstream &in = records.rest();
        if (kw == "newmtl") {
            if (!(in >> current)) throw InputError(where, "expected a material name after 'newmtl'");
            materials[current] = Material{};
            material_line[current] = where;
            continue;
        }
        if (current.empty() && (kw == "Kd" || kw == "Ke" || kw == "Ks" || kw == "Ns"))
            throw InputError(where, "'" + kw + "' before any 'newmtl'");
        if (kw == "Kd") materials[current].rho = read_rgb(in, where, kw);
        else if (kw == "Ke") materials[current].E = read_rgb(in, where, kw);
        else if (kw == "Ks") materials[current].rho_s = read_rgb(in, where, kw);
        else if (kw == "Ns") {
            if (!(in >> materials[current].phong_exponent)) throw InputError(where, "expected a number after 'Ns'");
        } else if (skipped.count(kw)) {
            warn_once(warned, records.path(), kw);
        } else {
            throw InputError(where, "unknown MTL statement '" + kw + "' (expected newmtl, Kd, Ke, Ks, Ns or a texture/optics statement)");
        }
    }
    for (const auto &[name, m] : materials) validate_material(m, material_line[name] + " (material " + name + ")");
    return materials;
}

// An OBJ index: 1-based, negative counts back from the last vertex read.
std::size_t resolve_index(const std::string &token, std::size_t n_vertices, const std::string &where) {
    const std::string first = token.substr(0, token.find('/'));
    char *end = nullptr;
    const long long i = std::strtoll(first.c_str(), &end, 10);
    if (first.empty() || *end != '\0') throw InputError(where, "expected a vertex index, found '" + token + "'");
    const long long resolved = i < 0 ? static_cast<long long>(n_vertices) + i : i - 1;
    if (i == 0 || resolved < 0 || resolved >= static_cast<long long>(n_vertices))
        throw InputError(where, "vertex index " + std::to_string(i) + " out of range (" + std::to_string(n_vertices) +
                                    " vertices so far)");
    return static_cast<std::size_t>(resolved);
}

/// Faces grouped by (group, material), in the order they first appear.
struct Bucket {
    std::string group, material, where;
    std::vector<Polygon> faces;
};

/// The OBJ file's faces by group and material; with `read_materials`, its MTL files too (else
/// `mtllib` and `usemtl` only name them).
struct ObjFile {
    std::vector<Bucket> buckets;
    std::map<std::string, Material> materials;
};

ObjFile parse_obj(const std::filesystem::path &path, bool read_materials) {
    TextRecords records(path, '#', "a text OBJ file");
    static const std::set<std::string> skipped{"vt", "vn", "vp", "s", "l", "p", "cstype", "deg", "bmat", "step",
                                               "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end",
                                               "con", "mg", "bevel", "c_interp", "d_interp", "lod", "usemap",
                                               "maplib", "shadow_obj", "trace_obj", "ctech", "stech"};
    std::vector<Point3> vertices;
    ObjFile out;
    std::map<std::string, Material> &materials = out.materials;
    bool have_mtllib = false;
    std::string group = "default", material;
    std::vector<Bucket> &buckets = out.buckets;
    std::map<std::pair<std::string, std::string>, std::size_t> bucket_of;
    std::set<std::string> warned;

    while (records.next()) {
        const std::string where = records.where();
        const std::string &kw = records.keyword();
        std::istringstream &in = records.rest();
        if (kw == "v") {
            // strtod, not operator>>, so that "nan" and "inf" are read and then rejected by name.
            Point3 p;
            for (int k = 0; k < 3; ++k) {
                std::string token;
                char *end = nullptr;
                if (!(in >> token) || (p[k] = std::strtod(token.c_str(), &end), *end != '\0'))
                    throw InputError(where, "expected 3 numbers after 'v'");
            }
            if (!all_finite(p)) throw InputError(where, "vertex is not finite (expected finite coordinates)");
            vertices.push_back(p);
        } else if (kw == "f") {
            Polygon poly;
            std::string token;
            while (in >> token) poly.outer.push_back(vertices[resolve_index(token, vertices.size(), where)]);
            const auto key = std::make_pair(group, material);
            auto it = bucket_of.find(key);
            if (it == bucket_of.end()) {
                it = bucket_of.emplace(key, buckets.size()).first;
                buckets.push_back({group, material, where, {}});
            }
            validate_polygon(poly, where + " (face " + std::to_string(buckets[it->second].faces.size()) + " of " + group + ")");
            buckets[it->second].faces.push_back(std::move(poly));
        } else if (kw == "o" || kw == "g") {
            std::string name, more;
            in >> name;
            while (in >> more) name += " " + more;
            group = name.empty() ? "default" : name;
        } else if (kw == "usemtl") {
            if (!(in >> material)) throw InputError(where, "expected a material name after 'usemtl'");
            if (have_mtllib && !materials.count(material))
                throw InputError(where, "material '" + material + "' is not defined in the MTL file");
        } else if (kw == "mtllib") {
            std::string file;
            if (!(in >> file)) throw InputError(where, "expected a file name after 'mtllib'");
            if (read_materials) {
                for (auto &[name, m] : load_mtl(path.parent_path() / file)) materials[name] = m;
                have_mtllib = true;
            }
        } else if (skipped.count(kw)) {
            warn_once(warned, records.path(), kw);
        } else {
            throw InputError(where, "unknown OBJ statement '" + kw + "' (expected v, f, o, g, usemtl or mtllib)");
        }
    }
    return out;
}

}  // namespace

Scene load_obj_scene(const std::filesystem::path &path) {
    ObjFile obj = parse_obj(path, true);
    std::vector<Bucket> &buckets = obj.buckets;
    std::map<std::string, Material> &materials = obj.materials;
    Scene scene;
    scene.source = path.string();
    scene.name = path.stem().string();
    std::map<std::string, int> materials_per_group;
    for (const Bucket &b : buckets) ++materials_per_group[b.group];
    for (Bucket &b : buckets) {
        Surface s;
        s.name = materials_per_group[b.group] > 1 ? b.group + "." + b.material : b.group;
        s.where = b.where;
        if (!b.material.empty() && materials.count(b.material)) {
            s.material = materials[b.material];
        } else {
            if (!b.material.empty()) throw InputError(b.where, "material '" + b.material + "' used without an 'mtllib'");
            s.material.rho = RGB(0.5);
            std::fprintf(stderr, "%s: warning: group '%s' has no material; using rho = 0.5\n", b.where.c_str(), b.group.c_str());
        }
        s.faces = std::move(b.faces);
        scene.surfaces.push_back(std::move(s));
    }
    validate_scene(scene);
    return scene;
}

std::vector<Polygon> load_obj_faces(const std::filesystem::path &path) {
    std::vector<Polygon> faces;
    for (Bucket &b : parse_obj(path, false).buckets)
        for (Polygon &p : b.faces) faces.push_back(std::move(p));
    if (faces.empty()) throw InputError(path.string(), "no faces (expected an OBJ mesh with faces)");
    return faces;
}

}  // namespace lambert
