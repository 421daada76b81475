// The scene model: named surfaces, each a set of planar polygons with one material, and a
// camera. Every loader (JSON, OBJ+MTL, View3D .vs3, PLY/OFF/STL/OBJ mesh files) produces a
// Scene that has already been validated: finite coordinates, non-degenerate planar faces,
// ρ ∈ [0,1), E ≥ 0, ρ + ρ_s ≤ 1. Errors are InputError naming the file and the place.
//
// Units: lengths in scene units (`meters_per_unit` converts to metres), exitance E
// and radiosity B in W/m² per RGB channel, reflectance dimensionless. A patch's normal is the
// right-hand-rule normal of its polygon; light leaves and arrives on that side only.
#pragma once

#include "core/math.h"

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lambert {

struct Material {
    RGB rho{0.0};              // diffuse reflectance, each channel in [0, 1)
    RGB E{0.0};                // emitted exitance, W/m² (radiance E/π)
    RGB rho_s{0.0};            // specular reflectance of the modified Phong lobe (path tracer)
    double phong_exponent = 0;  // Phong exponent n of that lobe
    bool is_emitter() const { return max_component(E) > 0; }
};

/// A planar polygon: outer boundary (counter-clockwise seen from the front) and holes.
struct Polygon {
    std::vector<Point3> outer;
    std::vector<std::vector<Point3>> holes;
    /// Its area: the outer loop's less the holes'.
    double area() const {
        double a = glm::length(vector_area(outer));
        for (const auto &h : holes) a -= glm::length(vector_area(h));
        return a;
    }
};

struct Surface {
    std::string name;
    Material material;
    std::vector<Polygon> faces;
    Vector3 velocity{0.0};          // linear motion: position at time t is p + t·velocity
    bool obstruction_only = false;  // blocks rays but gets no row or column (View3D 'O')
    std::string where;              // where it was defined ("file: /surfaces/3"), for messages
};

struct Camera {
    Point3 position{0.0, 0.0, 0.0};
    Point3 look_at{0.0, 0.0, 1.0};
    Vector3 up{0.0, 1.0, 0.0};
    double fov_y_deg = 40;        // vertical field of view
    int width = 256, height = 256;  // resolution in pixels
    double aperture_radius = 0;   // thin lens; 0 is a pinhole
    double focus_distance = 0;    // 0: the distance to look_at
    double shutter_open = 0, shutter_close = 0;  // seconds
};

struct ReferenceFormFactor {
    std::string from, to;  // surface names
    double value = 0;      // F_from→to, dimensionless
    std::string source;    // where the closed form comes from
};

struct ReferenceRadiosity {
    std::string surface;
    RGB B{0.0};  // W/m²
    std::string source;
};

/// Analytic reference values carried by a scene file.
struct Reference {
    std::vector<ReferenceFormFactor> form_factors;
    std::vector<ReferenceRadiosity> radiosity;
    std::string notes;
};

struct Scene {
    std::string name;
    std::string description;
    std::string citation;  // where the scene's data come from
    std::string source;    // the file it was read from, or "builtin:NAME"
    std::string length_unit = "m";
    double meters_per_unit = 1.0;
    std::vector<Surface> surfaces;
    std::optional<Camera> camera;
    Reference reference;

    bool has_emitter() const;
    const Surface *find_surface(std::string_view name) const;
};

/// Loads a built-in scene by name (see builtin_scene_names()) or a file by extension:
/// .json (Lambert scene), .obj (with its .mtl: one surface per o/g group), .vs3 (View3D),
/// .ply/.off/.stl (one surface). Throws InputError.
Scene load_scene(const std::string &name_or_path);

/// Parses a Lambert JSON scene. `where` names the text in messages; relative mesh paths are
/// resolved against `base_dir`.
Scene parse_scene_json(std::string_view text, const std::string &where,
                       const std::filesystem::path &base_dir);
Scene load_obj_scene(const std::filesystem::path &path);
Scene load_vs3_scene(const std::filesystem::path &path);
/// A PLY/OFF/STL/OBJ mesh file as faces of one surface named after the file.
std::vector<Polygon> load_mesh_faces(const std::filesystem::path &path);
/// ASCII OFF and PLY (ASCII, binary), our own readers (meshing/load_off.cpp, load_ply.cpp);
/// STL mesh files go through OpenMesh.
std::vector<Polygon> load_off_faces(const std::filesystem::path &path);
/// An OBJ file's faces, whatever their groups and materials (a mesh file named by a JSON scene):
/// the OBJ scene reader's parser, without reading the MTL files.
std::vector<Polygon> load_obj_faces(const std::filesystem::path &path);
std::vector<Polygon> load_ply_faces(const std::filesystem::path &path);

/// The built-in scenes, embedded from scenes/*.json at build time.
std::vector<std::string> builtin_scene_names();
std::optional<std::string_view> builtin_scene_text(std::string_view name);

/// Reads a whole file; InputError if missing or unreadable.
std::string read_text_file(const std::filesystem::path &path);

}  // namespace lambert
