// OFF meshes (ASCII [ST][C][N][4]OFF), read here rather than by OpenMesh, whose OFF reader
// trusts its counts and valences (fuzzing found it allocating whatever a negative count
// wrapped to). Vertex lines keep their first three numbers (colours, normals and texture
// coordinates after them are ignored), face lines their vertex indices.
#include "meshing/scene.h"
#include "meshing/text_records.h"
#include "meshing/validate.h"

#include <cmath>
#include <regex>

namespace lambert {

std::vector<Polygon> load_off_faces(const std::filesystem::path &path) {
    TextRecords r(path, '#', "an OFF file");
    if (!r.next()) throw InputError(path.string(), "empty file (expected an OFF file)");
    static const std::regex variants("(ST)?C?N?4?OFF");
    std::string magic = r.keyword();
    if (!std::regex_match(magic, variants))
        throw InputError(r.where(), "expected an ASCII OFF header ([ST][C][N][4]OFF; binary and nOFF files are not read), not '" +
                                        magic.substr(0, 20) + "'");
    // The counts may follow the magic on its line or come on the next.
    long long nv = -1, nf = -1, ne = 0;
    if (!(r.rest() >> nv)) {
        if (!r.next()) throw InputError(r.where(), "expected the vertex, face and edge counts");
        std::istringstream counts(r.keyword());
        counts >> nv;
    }
    r.rest() >> nf >> ne;
    if (nv < 0 || nf < 0 || ne < 0 || nv > 100'000'000 || nf > 100'000'000)
        throw InputError(r.where(), "expected the vertex, face and edge counts (non-negative, at most 10^8)");
    std::vector<Point3> vertices;
    vertices.reserve(static_cast<std::size_t>(std::min(nv, 1'000'000LL)));
    for (long long v = 0; v < nv; ++v) {
        if (!r.next()) throw InputError(r.where(), "the file ends after " + std::to_string(v) + " of " + std::to_string(nv) + " vertices");
        Point3 p;
        std::istringstream x(r.keyword());
        if (!(x >> p.x) || !(r.rest() >> p.y >> p.z) || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            throw InputError(r.where(), "expected a vertex: three finite coordinates");
        vertices.push_back(p);
    }
    std::vector<Polygon> faces;
    for (long long f = 0; f < nf; ++f) {
        if (!r.next()) throw InputError(r.where(), "the file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
        long long n = -1;
        std::istringstream count(r.keyword());
        if (!(count >> n) || n < 3 || n > 1'000'000) throw InputError(r.where(), "expected a face: a vertex count of at least 3, then the indices");
        Polygon p;
        for (long long k = 0; k < n; ++k) {
            long long index = -1;
            if (!(r.rest() >> index) || index < 0 || index >= nv)
                throw InputError(r.where(), "expected " + std::to_string(n) + " vertex indices in [0, " + std::to_string(nv) + ")");
            p.outer.push_back(vertices[static_cast<std::size_t>(index)]);
        }
        validate_polygon(p, path.string() + ": face " + std::to_string(f));
        faces.push_back(std::move(p));
    }
    if (faces.empty()) throw InputError(path.string(), "no faces (expected a valid off mesh with faces)");
    return faces;
}

}  // namespace lambert
