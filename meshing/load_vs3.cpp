// View3D's input formats (G. Walton, NISTIR 6925, 2002), as radiative heat-transfer engineers
// keep their models:
//   T title            C key=value ... (control; read and ignored)     ! comment (also trailing)
//   F 3 : vertices and surfaces apart
//     V  i  x y z
//     S  i  v1 v2 v3 v4  base  cmb  emit  name     (v4 = 0 for a triangle)
//   F 3a: each surface with its own geometry (BLAST's shape records)
//     S  i  shape  base  cmb  emit  name           (shape R rectangle, Q quadrilateral, T triangle)
//        x0 y0 z0  azimuth  tilt  data...           (on the lines after; data may run on)
//     The surface lies in the plane through (x0, y0, z0) whose front normal has the azimuth
//     (degrees clockwise from +y, north) and tilt (0 faces up, 90 is a wall, 180 faces down).
//     In that plane, u runs to the right and v up as seen from the front, from the origin:
//     R gives width and height (the origin its lower-left corner), Q four and T three (u, v)
//     pairs, counter-clockwise from the front.
//   O  i  ...  an obstruction-only surface: blocks, gets no row or column (in 3a: O i shape, the
//              rest of its first line optional)
//   End of data  (or E)
// A surface with base > 0 is a subsurface (a window in a wall): it is cut out of its base as a
// hole. A surface with cmb > 0 is combined into surface cmb. Emissivity ε gives ρ = 1 − ε
// (opaque, grey, diffuse); E = 0. Mask (M) and null (N) surfaces are not supported.
#include "core/error.h"
#include "meshing/scene.h"
#include "meshing/text_records.h"
#include "meshing/validate.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <sstream>

namespace lambert {

namespace {

/// A whole token as an integer or a number, so that "1.5" where an integer belongs is an error,
/// not 1 and ".5".
bool parse_integer(const std::string &token, long &out) {
    char *end = nullptr;
    out = std::strtol(token.c_str(), &end, 10);
    return !token.empty() && *end == '\0';
}
bool parse_number(const std::string &token, double &out) {
    char *end = nullptr;
    out = std::strtod(token.c_str(), &end);
    return !token.empty() && *end == '\0';
}

/// cos and sin of an angle in degrees, exact at multiples of 90° (so that a wall at azimuth 270
/// has its vertices where the file puts them, not 1.8e-16 off).
std::pair<double, double> cos_sin_degrees(double degrees) {
    double r = std::fmod(degrees, 360.0);
    if (r < 0) r += 360.0;
    if (r == 0) return {1.0, 0.0};
    if (r == 90) return {0.0, 1.0};
    if (r == 180) return {-1.0, 0.0};
    if (r == 270) return {0.0, -1.0};
    const double a = r * (kPi / 180.0);
    return {std::cos(a), std::sin(a)};
}

/// Format 3a's geometry of one surface: the numbers on the lines after its record, as many as its
/// shape needs, mapped from its plane into space.
Polygon read_shape_3a(TextRecords &records, char shape, const std::string &where, long id) {
    const std::size_t pairs = shape == 'R' ? 1 : shape == 'Q' ? 4 : 3;
    const std::size_t count = 5 + 2 * pairs;
    const std::string expected = std::string("the geometry of surface ") + std::to_string(id) + " on the lines after it: x y z azimuth tilt, then " +
                                 (shape == 'R' ? "width height" : shape == 'Q' ? "four u v pairs" : "three u v pairs");
    std::vector<double> x;
    while (x.size() < count) {
        if (!records.next()) throw InputError(where, "the file ends before " + expected);
        std::string token = records.keyword();
        do {
            double value;
            if (x.size() == count) throw InputError(records.where(), "'" + token + "' after " + expected);
            if (!parse_number(token, value) || !std::isfinite(value)) throw InputError(records.where(), "'" + token + "' where a finite number belongs (expected " + expected + ")");
            // Checked before the mapping adds them up, so that it cannot overflow: a vertex's
            // coordinates must stay below 1e75 anyway (validate_polygon).
            if (std::abs(value) > 1e75) throw InputError(records.where(), "'" + token + "' is too large (expected numbers below 1e75 in magnitude)");
            x.push_back(value);
        } while (records.rest() >> token);
    }
    std::vector<std::pair<double, double>> uv;
    if (shape == 'R') {
        const double w = x[5], h = x[6];
        if (!(w > 0 && h > 0)) throw InputError(where, "rectangle " + std::to_string(w) + " by " + std::to_string(h) + " (expected a positive width and height)");
        uv = {{0, 0}, {w, 0}, {w, h}, {0, h}};
    } else {
        for (std::size_t k = 0; k < pairs; ++k) uv.emplace_back(x[5 + 2 * k], x[6 + 2 * k]);
    }
    // The front normal n = (sin t sin a, sin t cos a, cos t); u = (−cos a, sin a, 0) runs to the
    // right as seen from the front and v = n × u up.
    const auto [ca, sa] = cos_sin_degrees(x[3]);
    const auto [ct, st] = cos_sin_degrees(x[4]);
    const Point3 origin(x[0], x[1], x[2]);
    const Vector3 u(-ca, sa, 0.0), v(-ct * sa, -ct * ca, st);
    Polygon polygon;
    for (const auto &[a, b] : uv) polygon.outer.push_back(origin + a * u + b * v);
    return polygon;
}

}  // namespace

Scene load_vs3_scene(const std::filesystem::path &path) {
    TextRecords records(path, '!', "a text View3D .vs3 file");

    Scene scene;
    scene.source = path.string();
    scene.name = path.stem().string();
    std::map<long, Point3> vertices;
    struct Raw {
        long id;
        Polygon polygon;
        long base = 0, cmb = 0;
        double emissivity = 1.0;
        std::string name, where;
        bool obstruction;
    };
    std::vector<Raw> raws;
    std::string format;  // "3" or "3a" once an F line has said which
    bool ended = false;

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
                std::string f;  // a whole token: "3a" is not 3
                if (!(in >> f)) throw InputError(where, "expected a format number after 'F'");
                if (f == "3A") f = "3a";
                if (f != "3" && f != "3a")
                    throw InputError(where, "geometry format " + f + " is not supported (expected F 3: V vertex and S/O surface records, or F 3a: R/Q/T shape records)");
                if (!format.empty() && f != format) throw InputError(where, "a second F line, format " + f + " after " + format);
                if (format.empty() && (!vertices.empty() || !raws.empty())) throw InputError(where, "F line after V or S records (expected it before them)");
                format = f;
                break;
            }
            case 'V': {
                if (format == "3a") throw InputError(where, "a V record in format 3a (its surfaces carry their own geometry; V belongs to F 3)");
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
                if (format.empty()) throw InputError(where, "a surface before the F line (expected 'F 3' or 'F 3a' first)");
                Raw r;
                r.where = where;
                r.obstruction = kw == "O";
                std::string token;
                auto integer = [&](long &out) { return (in >> token) && parse_integer(token, out); };
                // base cmb emit name, the tail of both formats' records.
                auto tail = [&] { return integer(r.base) && integer(r.cmb) && (in >> token) && parse_number(token, r.emissivity); };
                if (format == "3") {
                    long v[4];
                    if (!(integer(r.id) && integer(v[0]) && integer(v[1]) && integer(v[2]) && integer(v[3]) && tail()))
                        throw InputError(where, "expected '" + kw + " index v1 v2 v3 v4 base cmb emit name' (integers, then a number)");
                    for (int k = 0; k < 4; ++k) {
                        if (k == 3 && v[3] == 0) break;
                        const auto it = vertices.find(v[k]);
                        if (it == vertices.end()) throw InputError(where, "vertex " + std::to_string(v[k]) + " is not defined (expected a V record before it)");
                        r.polygon.outer.push_back(it->second);
                    }
                    in >> r.name;
                } else {
                    const std::string usage = "expected '" + kw + " index shape base cmb emit name' (shape R, Q or T; integers, then a number)";
                    std::string shape;
                    if (!(integer(r.id) && (in >> shape))) throw InputError(where, usage);
                    const char c = shape.size() == 1 ? char(std::toupper(static_cast<unsigned char>(shape[0]))) : '?';
                    if (c != 'R' && c != 'Q' && c != 'T') throw InputError(where, "shape '" + shape + "' (expected R, Q or T)");
                    // View3D reads no more of an obstruction's line; take what is there.
                    if (!(r.obstruction ? (in >> std::ws).eof() || tail() : tail())) throw InputError(where, usage);
                    if (r.id != static_cast<long>(raws.size()) + 1)
                        throw InputError(where, "surface " + std::to_string(r.id) + " out of sequence (expected " + std::to_string(raws.size() + 1) + ": format 3a numbers its surfaces from 1)");
                    in >> r.name;  // before the geometry's lines replace the record's
                    r.polygon = read_shape_3a(records, c, where, r.id);
                }
                if (r.name.empty()) r.name = "S" + std::to_string(r.id);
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
    if (format.empty()) throw InputError(path.string(), "no 'F 3' or 'F 3a' line (expected a View3D file)");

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
