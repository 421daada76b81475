// PLY meshes (ASCII and binary, little and big endian), read here rather than by OpenMesh, whose
// reader loops forever on a header without end_header and allocates whatever a list count says
// (fuzzing found both). Vertices keep x, y, z; faces their vertex_indices (or vertex_index);
// every other element and property is read past.
#include "meshing/scene.h"
#include "meshing/validate.h"

#include "core/error.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

namespace lambert {

namespace {
struct Property {
    std::string name, type, count_type;  // count_type set: a list
};
struct Element {
    std::string name;
    std::uint64_t count = 0;
    std::vector<Property> properties;
};

const std::map<std::string, int> &type_sizes() {
    static const std::map<std::string, int> sizes = {{"char", 1},    {"uchar", 1},  {"int8", 1},    {"uint8", 1},  {"short", 2},
                                                     {"ushort", 2},  {"int16", 2},  {"uint16", 2},  {"int", 4},    {"uint", 4},
                                                     {"int32", 4},   {"uint32", 4}, {"float", 4},   {"float32", 4}, {"double", 8},
                                                     {"float64", 8}};
    return sizes;
}

class Body {
  public:
    Body(const std::string &bytes, std::size_t start, int format, std::string where)
        : bytes_(bytes), pos_(start), format_(format), where_(std::move(where)), text_(bytes.substr(format == 0 ? start : bytes.size())) {}

    /// One value of `type`, as double.
    double read(const std::string &type) {
        if (format_ == 0) {
            double v;
            if (!(text_ >> v)) throw InputError(where_, "the data end early or hold a non-number (expected " + type + " values)");
            return v;
        }
        const int size = type_sizes().at(type);
        if (pos_ + size > bytes_.size()) throw InputError(where_, "the binary data end early");
        unsigned char raw[8];
        std::memcpy(raw, bytes_.data() + pos_, size);
        pos_ += size;
        const bool big = format_ == 2;
        if (big != (std::endian::native == std::endian::big))
            for (int k = 0; k < size / 2; ++k) std::swap(raw[k], raw[size - 1 - k]);
        auto as = [&](auto v) {
            std::memcpy(&v, raw, sizeof v);
            return static_cast<double>(v);
        };
        if (type == "char" || type == "int8") return as(std::int8_t{});
        if (type == "uchar" || type == "uint8") return as(std::uint8_t{});
        if (type == "short" || type == "int16") return as(std::int16_t{});
        if (type == "ushort" || type == "uint16") return as(std::uint16_t{});
        if (type == "int" || type == "int32") return as(std::int32_t{});
        if (type == "uint" || type == "uint32") return as(std::uint32_t{});
        if (type == "float" || type == "float32") return as(float{});
        return as(double{});
    }

  private:
    const std::string &bytes_;
    std::size_t pos_;
    int format_;  // 0 ascii, 1 little endian, 2 big endian
    std::string where_;
    std::istringstream text_;
};
}  // namespace

std::vector<Polygon> load_ply_faces(const std::filesystem::path &path) {
    const std::string where = path.string();
    const std::string bytes = read_text_file(path);
    std::size_t pos = 0;
    int number = 0, format = -1;
    std::vector<Element> elements;
    auto fail = [&](const std::string &what) { throw InputError(where + ":" + std::to_string(number), what); };
    bool ended = false;
    while (pos < bytes.size() && !ended) {
        const std::size_t eol = bytes.find('\n', pos);
        std::string line = bytes.substr(pos, eol == std::string::npos ? std::string::npos : eol - pos);
        pos = eol == std::string::npos ? bytes.size() : eol + 1;
        ++number;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream words(line);
        std::string key;
        words >> key;
        if (number == 1) {
            if (key != "ply") fail("expected 'ply' on the first line");
            continue;
        }
        if (key == "end_header") {
            ended = true;
        } else if (key == "comment" || key == "obj_info") {
        } else if (key == "format") {
            std::string name, version;
            words >> name >> version;
            format = name == "ascii" ? 0 : name == "binary_little_endian" ? 1 : name == "binary_big_endian" ? 2 : -1;
            if (format < 0 || version != "1.0" || !(words >> std::ws).eof())
                fail("expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
        } else if (key == "element") {
            Element e;
            std::string count;
            words >> e.name >> count;
            if (e.name.empty() || count.empty() || count.find_first_not_of("0123456789") != std::string::npos || count.size() > 12 ||
                std::stoull(count) > bytes.size())
                fail("expected 'element NAME COUNT' with a count the file can hold");
            e.count = std::stoull(count);
            elements.push_back(e);
        } else if (key == "property") {
            if (elements.empty()) fail("a property before any element");
            Property p;
            words >> p.type;
            if (p.type == "list") {
                words >> p.count_type >> p.type;
                if (!type_sizes().count(p.count_type) || !type_sizes().count(p.type) || p.count_type == "float" ||
                    p.count_type == "float32" || p.count_type == "double" || p.count_type == "float64")
                    fail("expected 'property list COUNT_TYPE ITEM_TYPE NAME' with an integer count type");
            } else if (!type_sizes().count(p.type)) {
                fail("unknown PLY property type '" + p.type + "'");
            }
            if (!(words >> p.name) || !(words >> std::ws).eof()) fail("expected one property name");
            elements.back().properties.push_back(p);
        } else {
            fail("unknown PLY header line '" + line.substr(0, 40) + "' (expected format, element, property, comment or end_header)");
        }
    }
    if (!ended) fail("the PLY header does not end (expected an end_header line)");
    if (format < 0) fail("no format line in the header");

    Body body(bytes, pos, format, where);
    std::vector<Point3> vertices;
    std::vector<std::vector<long long>> face_indices;
    for (const Element &e : elements) {
        for (std::uint64_t k = 0; k < e.count; ++k) {
            Point3 p(NAN);
            std::vector<long long> face;
            for (const Property &prop : e.properties) {
                if (prop.count_type.empty()) {
                    const double v = body.read(prop.type);
                    if (e.name == "vertex") {
                        if (prop.name == "x") p.x = v;
                        if (prop.name == "y") p.y = v;
                        if (prop.name == "z") p.z = v;
                    }
                    continue;
                }
                const double n = body.read(prop.count_type);
                if (!(n >= 0 && n <= 1e6 && n == std::floor(n)))
                    throw InputError(where + ": " + e.name + " " + std::to_string(k), "a list count of " + (std::ostringstream() << n).str() + " (expected 0 to 10^6)");
                const bool indices = e.name == "face" && (prop.name == "vertex_indices" || prop.name == "vertex_index");
                for (int m = 0; m < static_cast<int>(n); ++m) {
                    const double v = body.read(prop.type);
                    if (!indices) continue;
                    // A float-typed index list is legal PLY; its values must still be whole vertex numbers.
                    if (!(v == std::floor(v) && std::fabs(v) < 0x1p62))
                        throw InputError(where + ": face " + std::to_string(k),
                                         "a vertex index of " + (std::ostringstream() << v).str() + " (expected a whole vertex number)");
                    face.push_back(static_cast<long long>(v));
                }
            }
            if (e.name == "vertex") {
                if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                    throw InputError(where + ": vertex " + std::to_string(k), "expected finite x, y and z");
                vertices.push_back(p);
            } else if (e.name == "face") {
                face_indices.push_back(std::move(face));
            }
        }
    }
    std::vector<Polygon> faces;
    for (std::size_t f = 0; f < face_indices.size(); ++f) {
        Polygon p;
        if (face_indices[f].size() < 3) throw InputError(where + ": face " + std::to_string(f), "fewer than 3 vertices");
        for (const long long i : face_indices[f]) {
            if (i < 0 || static_cast<std::size_t>(i) >= vertices.size())
                throw InputError(where + ": face " + std::to_string(f), "vertex index " + std::to_string(i) + " out of range (there are " +
                                                                             std::to_string(vertices.size()) + " vertices)");
            p.outer.push_back(vertices[static_cast<std::size_t>(i)]);
        }
        validate_polygon(p, where + ": face " + std::to_string(f));
        faces.push_back(std::move(p));
    }
    if (faces.empty()) throw InputError(where, "no faces (expected a valid ply mesh with faces)");
    return faces;
}

}  // namespace lambert
