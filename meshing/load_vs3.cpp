// View3D's input format 3 (G. Walton, NISTIR 6925, 2002), as radiative heat-transfer engineers
// keep their models:
//   T title            C key=value ... (control; read and ignored)     F 3 (3-D format)
//   V  i  x y z                                                        ! comment (also trailing)
//   S  i  v1 v2 v3 v4  base  cmb  emit  name     (v4 = 0 for a triangle)
//   O  i  ... same ...  an obstruction-only surface: blocks, gets no row or column
//   End of data  (or E)
// A surface with base > 0 is a subsurface (a window in a wall): it is cut out of its base as a
// hole. A surface with cmb > 0 is combined into surface cmb. Emissivity ε gives ρ = 1 − ε
// (opaque, grey, diffuse); E = 0. Mask (M) and null (N) surfaces are not supported.
#include "core/error.h"
#include "meshing/scene.h"
#include "meshing/text_records.h"
#include "meshing/validate.h"

#include <algorithm>
#include <map>
#include <sstream>

namespace lambert {

Scene load_vs3_scene(const std::filesystem::path &path) {
    TextRecords records(path, '!', "a text View3D .vs3 file");

    Scene scene;
    scene.source = path.string();
    scene.name = path.stem().string();
    std::map<long, Point3> vertices;
    struct Raw {
        long id;
        Polygon polygon;
        long base, cmb;
        double emissivity;
        std::string name, where;
        bool obstruction;
    };
    std::vector<Raw> raws;
    bool format_seen = false, ended = false;

    while (!ended && records.next()) {
        const std::string where = records.where();
        const std::string &kw = records.keyword();
        std::istringstream &in = records.rest();
        switch (kw[0]) {
            case 'T': {
                std::string title;
                std::getline(in, title);
                scene.description = title.substr(std::min(title.find_first_not_of(' '), title.size()));
                break;
            }
            case 'C': break;
            case 'F': {
                std::string format;  // a whole token: "3a" (View3D's shape records R, Q, T) is not 3
                if (!(in >> format)) throw InputError(where, "expected a format number after 'F'");
                if (format != "3")
                    throw InputError(where, "geometry format " + format + " is not supported (expected F 3: V vertex and S/O surface records)");
                format_seen = true;
                break;
            }
            case 'V': {
                long id;
                Point3 p;
                if (!(in >> id >> p.x >> p.y >> p.z)) throw InputError(where, "expected 'V index x y z'");
                if (!all_finite(p)) throw InputError(where, "vertex is not finite (expected finite coordinates)");
                if (!vertices.emplace(id, p).second) throw InputError(where, "vertex " + std::to_string(id) + " defined twice");
                break;
            }
            case 'S':
            case 'O': {
                if (kw.size() != 1) throw InputError(where, "unknown record '" + kw + "'");
                Raw r;
                long v[4];
                // Whole tokens, so that "1.5" where an integer belongs is an error, not 1 and ".5".
                auto integer = [&](long &out) {
                    std::string token;
                    char *end = nullptr;
                    return (in >> token) && (out = std::strtol(token.c_str(), &end, 10), *end == '\0');
                };
                std::string emit_token;
                char *emit_end = nullptr;
                if (!(integer(r.id) && integer(v[0]) && integer(v[1]) && integer(v[2]) && integer(v[3]) && integer(r.base) &&
                      integer(r.cmb) && (in >> emit_token) &&
                      (r.emissivity = std::strtod(emit_token.c_str(), &emit_end), *emit_end == '\0')))
                    throw InputError(where, "expected '" + kw + " index v1 v2 v3 v4 base cmb emit name' (integers, then a number)");
                if (!(in >> r.name)) r.name = "S" + std::to_string(r.id);
                r.where = where;
                r.obstruction = kw == "O";
                for (int k = 0; k < 4; ++k) {
                    if (k == 3 && v[3] == 0) break;
                    const auto it = vertices.find(v[k]);
                    if (it == vertices.end()) throw InputError(where, "vertex " + std::to_string(v[k]) + " is not defined (expected a V record before it)");
                    r.polygon.outer.push_back(it->second);
                }
                if (!(r.emissivity > 0 && r.emissivity <= 1))
                    throw InputError(where, "emissivity " + std::to_string(r.emissivity) + " (expected 0 < emit ≤ 1; ρ = 1 − emit)");
                validate_polygon(r.polygon, where + " (surface " + std::to_string(r.id) + ")");
                raws.push_back(std::move(r));
                break;
            }
            case 'M':
            case 'N':
                throw InputError(where, std::string(kw[0] == 'M' ? "mask" : "null") + " surfaces are not supported (expected S or O)");
            case 'E':
                ended = true;
                break;
            default: throw InputError(where, "unknown record '" + kw + "' (expected T, C, F, V, S, O or End)");
        }
    }
    if (!format_seen) throw InputError(path.string(), "no 'F 3' line (expected a View3D format-3 file)");

    std::map<long, std::size_t> index_of;
    for (std::size_t k = 0; k < raws.size(); ++k) {
        if (!index_of.emplace(raws[k].id, k).second)
            throw InputError(raws[k].where, "surface " + std::to_string(raws[k].id) + " defined twice");
    }
    // Subsurfaces become holes of their base; combined surfaces join their target.
    for (const Raw &r : raws) {
        if (r.base > 0) {
            const auto it = index_of.find(r.base);
            if (it == index_of.end()) throw InputError(r.where, "base surface " + std::to_string(r.base) + " does not exist");
            Raw &base = raws[it->second];
            std::vector<Point3> hole = r.polygon.outer;
            std::reverse(hole.begin(), hole.end());
            base.polygon.holes.push_back(std::move(hole));
            validate_polygon(base.polygon, base.where + " (surface " + std::to_string(base.id) + " with its subsurfaces)");
        }
    }
    std::map<long, std::size_t> surface_of;  // View3D id → scene surface
    for (const Raw &r : raws) {
        if (r.cmb > 0) continue;
        Surface s;
        s.name = r.name;
        s.where = r.where;
        s.material.rho = RGB(1.0 - r.emissivity);
        s.obstruction_only = r.obstruction;
        s.faces.push_back(r.polygon);
        surface_of[r.id] = scene.surfaces.size();
        scene.surfaces.push_back(std::move(s));
    }
    for (const Raw &r : raws) {
        if (r.cmb <= 0) continue;
        const auto it = surface_of.find(r.cmb);
        if (it == surface_of.end()) throw InputError(r.where, "combine target " + std::to_string(r.cmb) + " is not a plain surface");
        scene.surfaces[it->second].faces.push_back(r.polygon);
    }
    // View3D allows repeated names; Lambert's surfaces are addressed by name, so number repeats.
    std::map<std::string, int> seen;
    for (Surface &s : scene.surfaces)
        if (seen[s.name]++ > 0) s.name += "#" + std::to_string(seen[s.name]);
    validate_scene(scene);
    return scene;
}

}  // namespace lambert
