// The module `lambert._lambert`: its exceptions, and the scene side (Scene, Camera, Surface,
// Patches, load_scene, scenes from arrays, read_image). The computations are in
// compute_bindings.cpp.
#include "python/bindings.h"

#include "core/error.h"
#include "core/film.h"
#include "core/image.h"
#include "meshing/validate.h"

#include <pybind11/stl.h>

#include <cstddef>
#include <limits>

namespace lambert::python {

const RayScene &PyPatches::rays() const {
    std::call_once(built_, [this] {
        quads_ = mesh->index_quads();
        rays_ = std::make_unique<RayScene>(mesh->vertices, quads_);
    });
    return *rays_;
}

namespace {

py::tuple rgb(const RGB &v) { return py::make_tuple(v.x, v.y, v.z); }

Vector3 vec3(const py::handle &h, const std::string &where) {
    const auto v = py::cast<std::vector<double>>(h);
    if (v.size() != 3) throw InputError(where, "expected three numbers, found " + std::to_string(v.size()));
    return {v[0], v[1], v[2]};
}

/// Byte offset of a member within the first element of a vector of structs (Patch and Point3
/// hold glm vectors, which offsetof does not promise to handle).
template <class S, class M>
py::ssize_t offset_of(const S &first, const M &member) {
    return reinterpret_cast<const char *>(&member) - reinterpret_cast<const char *>(&first);
}

/// One material channel array (S × 3) row as RGB.
RGB row3(const py::array_t<double, py::array::c_style | py::array::forcecast> &a, py::ssize_t s) {
    const auto r = a.unchecked<2>();
    return {r(s, 0), r(s, 1), r(s, 2)};
}

/// A Scene from NumPy arrays: faces as a flat index list with offsets, each face's surface, and
/// per surface its name and material. Validated as every loader validates: InputError naming
/// the face or the surface.
PyScene scene_from_arrays(const py::array_t<double, py::array::c_style | py::array::forcecast> &vertices,
                          const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> &indices,
                          const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> &offsets,
                          const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> &surface_of_face,
                          const std::vector<std::string> &names,
                          const py::array_t<double, py::array::c_style | py::array::forcecast> &rho,
                          const py::array_t<double, py::array::c_style | py::array::forcecast> &E,
                          const py::array_t<double, py::array::c_style | py::array::forcecast> &rho_s,
                          const py::array_t<double, py::array::c_style | py::array::forcecast> &phong,
                          const std::vector<bool> &obstruction, const std::string &name) {
    const std::string where = "scene arrays";
    if (vertices.ndim() != 2 || vertices.shape(1) != 3)
        throw InputError(where + ": vertices", "expected an array of shape (V, 3)");
    const auto S = static_cast<py::ssize_t>(names.size());
    const py::ssize_t faces = offsets.size() - 1;
    if (faces < 1) throw InputError(where + ": faces", "expected at least one face");
    if (surface_of_face.size() != faces)
        throw InputError(where + ": surface_ids", "expected one surface id per face (" + std::to_string(faces) + "), found " +
                                                      std::to_string(surface_of_face.size()));
    for (const auto *a : {&rho, &E, &rho_s})
        if (a->ndim() != 2 || a->shape(0) != S || a->shape(1) != 3)
            throw InputError(where + ": materials", "expected (S, 3) arrays of rho, E and rho_s, one row per surface name");
    if (phong.size() != S || static_cast<py::ssize_t>(obstruction.size()) != S)
        throw InputError(where + ": materials", "expected one phong exponent and one obstruction flag per surface");

    Scene scene;
    scene.name = name;
    scene.source = "arrays:" + name;
    for (py::ssize_t s = 0; s < S; ++s) {
        Surface surface;
        surface.name = names[static_cast<std::size_t>(s)];
        surface.material.rho = row3(rho, s);
        surface.material.E = row3(E, s);
        surface.material.rho_s = row3(rho_s, s);
        surface.material.phong_exponent = phong.at(s);
        surface.obstruction_only = obstruction[static_cast<std::size_t>(s)];
        surface.where = where + ": surface " + std::to_string(s) + " (" + surface.name + ")";
        validate_material(surface.material, surface.where);
        scene.surfaces.push_back(std::move(surface));
    }
    const auto V = vertices.unchecked<2>();
    const auto idx = indices.unchecked<1>();
    const auto off = offsets.unchecked<1>();
    const auto sid = surface_of_face.unchecked<1>();
    for (py::ssize_t f = 0; f < faces; ++f) {
        const std::string at = where + ": face " + std::to_string(f);
        if (sid(f) < 0 || sid(f) >= S)
            throw InputError(at, "surface id " + std::to_string(sid(f)) + " is not in [0, " + std::to_string(S) + ")");
        if (off(f) < 0 || off(f + 1) < off(f) || off(f + 1) > indices.size()) throw InputError(at, "face offsets out of order");
        Polygon polygon;
        for (std::int64_t k = off(f); k < off(f + 1); ++k) {
            const std::int64_t v = idx(k);
            if (v < 0 || v >= vertices.shape(0))
                throw InputError(at, "vertex index " + std::to_string(v) + " is not in [0, " + std::to_string(vertices.shape(0)) + ")");
            polygon.outer.emplace_back(V(v, 0), V(v, 1), V(v, 2));
        }
        validate_polygon(polygon, at);
        scene.surfaces[static_cast<std::size_t>(sid(f))].faces.push_back(std::move(polygon));
    }
    for (const Surface &s : scene.surfaces)
        if (s.faces.empty()) throw InputError(s.where, "expected at least one face with this surface id");
    validate_scene(scene);
    return PyScene{std::make_shared<Scene>(std::move(scene))};
}

Camera make_camera(const py::handle &position, const py::handle &look_at, const py::handle &up, double fov_y_deg, int width, int height,
                   double aperture_radius, double focus_distance, const py::handle &shutter) {
    Camera c;
    c.position = vec3(position, "Camera.position");
    c.look_at = vec3(look_at, "Camera.look_at");
    c.up = vec3(up, "Camera.up");
    c.fov_y_deg = fov_y_deg;
    c.width = width;
    c.height = height;
    c.aperture_radius = aperture_radius;
    c.focus_distance = focus_distance;
    const auto t = py::cast<std::vector<double>>(shutter);
    if (t.size() != 2) throw InputError("Camera.shutter", "expected (open, close) in seconds");
    c.shutter_open = t[0];
    c.shutter_close = t[1];
    validate_camera(c, "Camera");
    return c;
}

py::dict reference_dict(const Reference &r) {
    py::list ff, rad;
    for (const auto &f : r.form_factors)
        ff.append(py::dict(py::arg("from") = f.from, py::arg("to") = f.to, py::arg("value") = f.value, py::arg("source") = f.source));
    for (const auto &b : r.radiosity) rad.append(py::dict(py::arg("surface") = b.surface, py::arg("B") = rgb(b.B), py::arg("source") = b.source));
    return py::dict(py::arg("form_factors") = ff, py::arg("radiosity") = rad, py::arg("notes") = r.notes);
}

/// An exception of the module's class `type` with the library's message, and where / message
/// attributes when the library named the place.
void set_error(const py::object &type, const std::string &what, const std::string &where = {}, const std::string &message = {}) {
    py::object e = type(what);
    e.attr("where") = where;
    e.attr("message") = message.empty() ? what : message;
    PyErr_SetObject(type.ptr(), e.ptr());
}

}  // namespace

void bind_scene(py::module_ &m) {
    py::class_<Camera>(m, "Camera", "A pinhole or thin-lens camera (the scene file's \"camera\"); lengths in scene units.")
        .def(py::init(&make_camera), py::arg("position"), py::arg("look_at"), py::arg("up") = py::make_tuple(0.0, 1.0, 0.0),
             py::arg("fov_y_deg") = 40.0, py::arg("width") = 256, py::arg("height") = 256, py::arg("aperture_radius") = 0.0,
             py::arg("focus_distance") = 0.0, py::arg("shutter") = py::make_tuple(0.0, 0.0))
        .def_property_readonly("position", [](const Camera &c) { return rgb(c.position); })
        .def_property_readonly("look_at", [](const Camera &c) { return rgb(c.look_at); })
        .def_property_readonly("up", [](const Camera &c) { return rgb(c.up); })
        .def_readonly("fov_y_deg", &Camera::fov_y_deg)
        .def_readonly("width", &Camera::width)
        .def_readonly("height", &Camera::height)
        .def_readonly("aperture_radius", &Camera::aperture_radius)
        .def_readonly("focus_distance", &Camera::focus_distance)
        .def_property_readonly("shutter", [](const Camera &c) { return py::make_tuple(c.shutter_open, c.shutter_close); })
        .def("__repr__", [](const Camera &c) {
            return "Camera(position=" + py::repr(rgb(c.position)).cast<std::string>() + ", look_at=" + py::repr(rgb(c.look_at)).cast<std::string>() +
                   ", fov_y_deg=" + std::to_string(c.fov_y_deg) + ", width=" + std::to_string(c.width) + ", height=" + std::to_string(c.height) + ")";
        });

    py::class_<Surface>(m, "Surface", "A named surface: its material, faces and motion (read-only).")
        .def_readonly("name", &Surface::name)
        .def_property_readonly("rho", [](const Surface &s) { return rgb(s.material.rho); }, "diffuse reflectance (r, g, b)")
        .def_property_readonly("E", [](const Surface &s) { return rgb(s.material.E); }, "emitted exitance (r, g, b), W/m²")
        .def_property_readonly("rho_s", [](const Surface &s) { return rgb(s.material.rho_s); }, "specular (Phong) reflectance")
        .def_property_readonly("phong_exponent", [](const Surface &s) { return s.material.phong_exponent; })
        .def_property_readonly("velocity", [](const Surface &s) { return rgb(s.velocity); })
        .def_readonly("obstruction_only", &Surface::obstruction_only)
        .def_property_readonly("face_count", [](const Surface &s) { return s.faces.size(); })
        .def_property_readonly("area", [](const Surface &s) {
            double a = 0;
            for (const Polygon &p : s.faces) a += p.area();
            return a;
        })
        .def("__repr__", [](const Surface &s) { return "Surface('" + s.name + "', " + std::to_string(s.faces.size()) + " faces)"; });

    py::class_<PyScene>(m, "Scene")
        .def_property_readonly("name", [](const PyScene &s) { return s.scene->name; })
        .def_property_readonly("description", [](const PyScene &s) { return s.scene->description; })
        .def_property_readonly("citation", [](const PyScene &s) { return s.scene->citation; })
        .def_property_readonly("source", [](const PyScene &s) { return s.scene->source; })
        .def_property_readonly("length_unit", [](const PyScene &s) { return s.scene->length_unit; })
        .def_property_readonly("meters_per_unit", [](const PyScene &s) { return s.scene->meters_per_unit; })
        .def_property_readonly("surfaces", [](const PyScene &s) { return s.scene->surfaces; })
        .def_property_readonly("face_count", [](const PyScene &s) {
            std::size_t n = 0;
            for (const Surface &f : s.scene->surfaces) n += f.faces.size();
            return n;
        })
        .def_property_readonly("has_emitter", [](const PyScene &s) { return s.scene->has_emitter(); })
        .def_property_readonly("reference", [](const PyScene &s) { return reference_dict(s.scene->reference); })
        .def_property(
            "camera", [](const PyScene &s) { return s.scene->camera; },
            [](PyScene &s, const std::optional<Camera> &c) { s.scene->camera = c; })
        .def("_mesh",
             [](const PyScene &s, double max_edge, int patches, double max_memory_gb) {
                 MeshingOptions o;
                 o.max_edge = max_edge > 0 ? max_edge : patches > 0 ? 0.0 : std::numeric_limits<double>::infinity();
                 o.target_patches = patches;
                 o.max_memory = static_cast<std::size_t>(max_memory_gb * 1e9);
                 auto p = std::make_shared<PyPatches>();
                 p->scene = s.scene;
                 p->mesh = interruptible([&] { return std::make_shared<const PatchMesh>(mesh_scene(*s.scene, o)); });
                 return p;
             })
        .def("__repr__", [](const PyScene &s) {
            return "Scene('" + s.scene->name + "', " + std::to_string(s.scene->surfaces.size()) + " surfaces, source '" + s.scene->source + "')";
        });

    py::class_<PyPatches, std::shared_ptr<PyPatches>>(m, "Patches")
        .def_property_readonly("scene", [](const PyPatches &p) { return PyScene{std::const_pointer_cast<Scene>(p.scene)}; })
        .def("__len__", [](const PyPatches &p) { return p.mesh->patches.size(); })
        .def_property_readonly("radiating", [](const PyPatches &p) { return p.mesh->radiating_patches; })
        .def_property_readonly("max_edge", [](const PyPatches &p) { return p.mesh->max_edge; })
        .def_property_readonly("vertices", [](py::object self) {
            const PatchMesh &mesh = *self.cast<const PyPatches &>().mesh;
            const auto n = static_cast<py::ssize_t>(mesh.vertices.size());
            return view<double>(&mesh.vertices.data()->x, {n, 3}, {static_cast<py::ssize_t>(sizeof(Point3)), sizeof(double)}, self);
        })
        .def_property_readonly("faces", [](py::object self) {
            const PatchMesh &mesh = *self.cast<const PyPatches &>().mesh;
            const auto n = static_cast<py::ssize_t>(mesh.patches.size());
            return view<std::uint32_t>(mesh.patches[0].v.data(), {n, 4}, {static_cast<py::ssize_t>(sizeof(Patch)), sizeof(std::uint32_t)}, self);
        })
        .def_property_readonly("surface_ids", [](py::object self) {
            const PatchMesh &mesh = *self.cast<const PyPatches &>().mesh;
            return view<std::uint32_t>(&mesh.patches[0].surface, {static_cast<py::ssize_t>(mesh.patches.size())}, {sizeof(Patch)}, self);
        })
        .def_property_readonly("areas", [](py::object self) {
            const PatchMesh &mesh = *self.cast<const PyPatches &>().mesh;
            return view<double>(&mesh.patches[0].area, {static_cast<py::ssize_t>(mesh.patches.size())}, {sizeof(Patch)}, self);
        })
        .def_property_readonly("normals", [](py::object self) {
            const PatchMesh &mesh = *self.cast<const PyPatches &>().mesh;
            return view<double>(&mesh.patches[0].normal.x, {static_cast<py::ssize_t>(mesh.patches.size()), 3}, {sizeof(Patch), sizeof(double)}, self);
        })
        .def_property_readonly("centroids", [](py::object self) {
            const PatchMesh &mesh = *self.cast<const PyPatches &>().mesh;
            return view<double>(&mesh.patches[0].centroid.x, {static_cast<py::ssize_t>(mesh.patches.size()), 3}, {sizeof(Patch), sizeof(double)}, self);
        })
        .def_property_readonly("surface_names", [](const PyPatches &p) {
            std::vector<std::string> names;
            for (const PatchSurface &s : p.mesh->surfaces) names.push_back(s.name);
            return names;
        })
        .def_property_readonly("surface_areas", [](const PyPatches &p) {
            const auto &s = p.mesh->surfaces;
            return matrix(static_cast<py::ssize_t>(s.size()), 1, [&](py::ssize_t i, py::ssize_t) { return s[static_cast<std::size_t>(i)].area; })
                .attr("reshape")(-1);
        })
        .def_property_readonly("rho", [](const PyPatches &p) {
            const PatchMesh &mesh = *p.mesh;
            return matrix(mesh.radiating_patches, 3, [&](py::ssize_t i, py::ssize_t c) { return mesh.surfaces[mesh.patches[static_cast<std::size_t>(i)].surface].material.rho[static_cast<int>(c)]; });
        })
        .def_property_readonly("E", [](const PyPatches &p) {
            const PatchMesh &mesh = *p.mesh;
            return matrix(mesh.radiating_patches, 3, [&](py::ssize_t i, py::ssize_t c) { return mesh.surfaces[mesh.patches[static_cast<std::size_t>(i)].surface].material.E[static_cast<int>(c)]; });
        })
        .def("__repr__", [](const PyPatches &p) {
            return "Patches(" + std::to_string(p.mesh->patches.size()) + " patches, " + std::to_string(p.mesh->radiating_patches) + " radiating, " +
                   std::to_string(p.mesh->surfaces.size()) + " surfaces, scene '" + p.scene->name + "')";
        });

    m.def("builtin_scenes", &builtin_scene_names, "The names of the built-in scenes.");
    m.def("_load_scene", [](const std::string &name) {
        return PyScene{std::make_shared<Scene>(interruptible([&] { return load_scene(name); }))};
    });
    m.def("_scene_from_arrays", &scene_from_arrays);
    m.def("_read_image", [](const std::string &path) {
        Image image = interruptible([&] { return read_image(path); });
        py::array_t<float> a({static_cast<py::ssize_t>(image.height), static_cast<py::ssize_t>(image.width), static_cast<py::ssize_t>(image.channels)});
        std::copy(image.pixels.begin(), image.pixels.end(), a.mutable_data());
        std::vector<std::string> names = image.channel_names;
        if (names.empty()) {
            const char *rgb_names[] = {"R", "G", "B", "A"};
            for (int c = 0; c < image.channels; ++c) names.push_back(c < 4 ? rgb_names[c] : "channel" + std::to_string(c));
        }
        py::dict attributes;
        for (const auto &[k, v] : image.attributes) attributes[py::str(k)] = v;
        return py::make_tuple(a, names, attributes);
    });
}

}  // namespace lambert::python

PYBIND11_MODULE(_lambert, m) {
    namespace py = pybind11;
    using namespace lambert;
    m.doc() = "Lambert's compiled core; use the package `lambert`, which wraps it.";
    // The Python classes of the library's errors; lambert/__init__.py re-exports them.
    static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
    static py::exception<ResourceError> resource_error(m, "ResourceError", PyExc_MemoryError);
    static py::exception<NumericError> numeric_error(m, "NumericError", PyExc_ArithmeticError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const InputError &e) {
            python::set_error(input_error, e.what(), e.where(), e.message());
        } catch (const ResourceError &e) {
            python::set_error(resource_error, e.what());
        } catch (const NumericError &e) {
            python::set_error(numeric_error, e.what());
        } catch (const Interrupted &) {
            PyErr_SetNone(PyExc_KeyboardInterrupt);
        }
    });
    python::bind_scene(m);
    python::bind_compute(m);
}
