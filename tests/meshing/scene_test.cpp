// Scene loaders: the JSON format's strictness and primitives, OBJ+MTL groups, View3D .vs3,
// and mesh files through OpenMesh.
#include "core/error.h"
#include "meshing/scene.h"
#include "test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>

#include <fstream>

using namespace lambert;

namespace {
Scene parse(const std::string &text) { return parse_scene_json(text, "t.json", "."); }
void write(const std::filesystem::path &p, const std::string &text) { std::ofstream(p) << text; }
double area(const Surface &s) {
    double a = 0;
    for (const Polygon &p : s.faces) {
        a += glm::length(vector_area(p.outer));
        for (const auto &h : p.holes) a -= glm::length(vector_area(h));
    }
    return a;
}
const char *kSquare = R"("type": "rectangle", "corner": [0,0,0], "edge1": [1,0,0], "edge2": [0,1,0])";
}  // namespace

TEST_CASE("scene JSON: every built-in scene loads and carries what it says", "[scene]") {
    for (const std::string &name : builtin_scene_names()) {
        INFO(name);
        const Scene s = load_scene(name);
        REQUIRE(!s.surfaces.empty());
        REQUIRE(!s.description.empty());
        REQUIRE(s.source == "builtin:" + name);
    }
    const Scene cornell = load_scene("cornell");
    REQUIRE(cornell.length_unit == "mm");
    REQUIRE(cornell.camera);
    REQUIRE(cornell.camera->position == Point3(278, 273, -800));
    REQUIRE(cornell.camera->fov_y_deg == Approx(2 * std::atan(12.5 / 35.0) * 180 / kPi));
    REQUIRE(cornell.find_surface("light")->material.is_emitter());
    REQUIRE(area(*cornell.find_surface("ceiling")) == Approx(556.0 * 559.2 - 130.0 * 105.0));
    REQUIRE(load_scene("parallel_squares").reference.form_factors.at(0).value == Approx(0.199824896));
}

TEST_CASE("scene JSON: unknown keys are errors naming their JSON pointer", "[scene]") {
    const std::string text = std::string(R"({"surfaces": [{"name": "a", "material": {"rho": 0.5, "reflectence": 1}, )") + kSquare + "}]}";
    REQUIRE_THROWS_WITH(parse(text), Catch::Contains("t.json: /surfaces/0/material/reflectence: error: unknown key"));
    REQUIRE_THROWS_WITH(parse(std::string(R"({"surfaces": [{"name": "a", "materal": {"rho": 0.5}, )") + kSquare + "}]}"),
                        Catch::Contains("/surfaces/0/materal: error: unknown key \"materal\" (did you mean \"material\"?)"));
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": [], "camra": {}})"), Catch::Contains("t.json: /camra: error: unknown key"));
}

TEST_CASE("scene JSON: wrong types and values name their place", "[scene]") {
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": "x"})"), Catch::Contains("t.json: /surfaces: error: expected an array"));
    REQUIRE_THROWS_WITH(parse(std::string(R"({"surfaces": [{"name": "a", "material": {"rho": [0.5, 1.0, 0.2]}, )") + kSquare + "}]}"),
                        Catch::Contains("/surfaces/0/material: error: rho (green) is 1"));
    REQUIRE_THROWS_WITH(parse(std::string(R"({"surfaces": [{"name": "a", "material": {"E": -1}, )") + kSquare + "}]}"),
                        Catch::Contains("E (red) is -1"));
    REQUIRE_THROWS_WITH(parse(std::string(R"({"surfaces": [{"name": "a", "material": {"rho": 0.6, "rho_s": 0.5}, )") + kSquare + "}]}"),
                        Catch::Contains("energy conservation"));
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": [{"name": "a", "material": "nope", "type": "disk"}]})"),
                        Catch::Contains("/surfaces/0/material: error: unknown material"));
    REQUIRE_THROWS_WITH(parse("{\"surfaces\": [\n  {\"name\": \"a\",,}]}"), Catch::Contains("t.json:2:") && Catch::Contains("malformed JSON"));
    REQUIRE_THROWS_WITH(parse("   \n"), Catch::Contains("empty file"));
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": []})"), Catch::Contains("no surfaces"));
}

TEST_CASE("scene JSON: geometry errors name the face", "[scene]") {
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": [{"name": "a", "material": {}, "type": "quad", "vertices": [[0,0,0],[1,0,0],[1,1,0.2],[0,1,0]]}]})"),
                        Catch::Contains("/surfaces/0: error: non-planar polygon"));
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": [{"name": "a", "material": {}, "type": "triangle", "vertices": [[0,0,0],[1,0,0],[2,0,0]]}]})"),
                        Catch::Contains("zero-area face"));
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": [{"name": "a", "material": {}, "type": "polygon", "vertices": [[0,0,0],[2,0,0],[0,1,0],[1,1,0]]}]})"),
                        Catch::Contains("self-intersecting"));
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": [{"name": "a", "material": {}, "type": "mesh", "vertices": [[0,0,0],[1,0,0],[0,1,0]], "faces": [[0,1,2],[0,1,1]]}]})"),
                        Catch::Contains("/surfaces/0/faces/1: error: face is degenerate"));
    REQUIRE_THROWS_WITH(parse(R"({"surfaces": [{"name": "a", "material": {}, "type": "mesh", "vertices": [[0,0,0],[1,0,0],[0,1,0]], "faces": [[0,1,7]]}]})"),
                        Catch::Contains("/surfaces/0/faces/0/2: error: expected an integer in [0, 2]"));
}

TEST_CASE("scene JSON: primitives have the areas and normals they should", "[scene]") {
    const Scene s = parse(R"({"surfaces": [
      {"name": "box", "material": {}, "type": "box", "min": [0,0,0], "max": [1,2,3], "normals": "inward", "omit": ["+z"]},
      {"name": "disk", "material": {}, "type": "disk", "center": [0,0,0], "normal": [0,0,2], "radius": 2, "segments": 8},
      {"name": "ball", "material": {}, "type": "sphere", "center": [1,1,1], "radius": 1, "segments": 16},
      {"name": "tube", "material": {}, "type": "cylinder", "base": [0,0,0], "axis": [0,0,2], "radius": 1, "segments": 12, "caps": true}
    ]})");
    const Surface &box = *s.find_surface("box");
    REQUIRE(box.faces.size() == 5);
    REQUIRE(area(box) == Approx(2 * (1 * 2 + 1 * 3 + 2 * 3) - 1 * 2));
    for (const Polygon &p : box.faces) {  // inward: the normal points at the centre
        Point3 c(0.0);
        for (const Point3 &q : p.outer) c += q / 4.0;
        REQUIRE(glm::dot(vector_area(p.outer), Point3(0.5, 1, 1.5) - c) > 0);
    }
    const Surface &disk = *s.find_surface("disk");
    REQUIRE(area(disk) == Approx(0.5 * 8 * 4 * std::sin(2 * kPi / 8)));  // regular octagon, radius 2
    REQUIRE(glm::normalize(vector_area(disk.faces[0].outer)).z == Approx(1.0));
    for (const Polygon &p : s.find_surface("ball")->faces) {  // outward
        Point3 c(0.0);
        for (const Point3 &q : p.outer) c += q / double(p.outer.size());
        REQUIRE(glm::dot(vector_area(p.outer), c - Point3(1, 1, 1)) > 0);
    }
    const Surface &tube = *s.find_surface("tube");
    REQUIRE(tube.faces.size() == 14);
    REQUIRE(area(tube) == Approx(12 * 2 * (2 * std::sin(kPi / 12)) + 2 * 0.5 * 12 * std::sin(2 * kPi / 12)));
    for (const Polygon &p : tube.faces) {
        Point3 c(0.0);
        for (const Point3 &q : p.outer) c += q / double(p.outer.size());
        REQUIRE(glm::dot(vector_area(p.outer), c - Point3(0, 0, 1)) > 0);
    }
}

TEST_CASE("OBJ + MTL: groups are surfaces, Kd is rho, Ke is E", "[scene][obj]") {
    test::TempDir dir;
    write(dir / "room.mtl", "newmtl wall\nKd 0.5 0.6 0.7\nnewmtl lamp\nKd 0.1\nKe 10 10 9\nillum 2\n");
    write(dir / "room.obj",
          "mtllib room.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nvn 0 0 1\n"
          "g floor\nusemtl wall\nf 1 2 3 4\no lamp\nusemtl lamp\nf 1//1 6//1 5//1\nf -6 -5 -1\n");
    const Scene s = load_scene((dir / "room.obj").string());
    REQUIRE(s.surfaces.size() == 2);
    REQUIRE(s.surfaces[0].name == "floor");
    REQUIRE(s.surfaces[0].material.rho == RGB(0.5, 0.6, 0.7));
    REQUIRE(s.surfaces[1].name == "lamp");
    REQUIRE(s.surfaces[1].faces.size() == 2);
    REQUIRE(s.surfaces[1].material.E == RGB(10, 10, 9));
    REQUIRE(s.surfaces[1].material.rho == RGB(0.1));
    write(dir / "bad.obj", "mtllib room.mtl\nv 0 0 0\nv 1 0 0\nf 1 2 3\n");
    REQUIRE_THROWS_WITH(load_scene((dir / "bad.obj").string()), Catch::EndsWith("bad.obj:4: error: vertex index 3 out of range (2 vertices so far)"));
    write(dir / "badmtl.mtl", "newmtl x\nKd 1.2 0 0\n");
    write(dir / "badmtl.obj", "mtllib badmtl.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n");
    REQUIRE_THROWS_WITH(load_scene((dir / "badmtl.obj").string()), Catch::Contains("badmtl.mtl:1 (material x): error: rho (red) is 1.2"));
}

TEST_CASE("mesh files: an OBJ named by a JSON scene is one surface, read by the OBJ scene reader's parser", "[scene][mesh][obj]") {
    test::TempDir dir;
    // Two groups and a material whose MTL file does not exist: a mesh file's groups and
    // materials are ignored (the JSON surface has the material), so neither is an error.
    write(dir / "two.obj", "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\n"
                           "g a\nusemtl m\nf 1 2 3 4\ng b\nf 4/1 3/1 5/1\n");
    write(dir / "scene.json", R"({"surfaces": [{"name": "m", "material": {"rho": 0.3}, "type": "mesh", "file": "two.obj"}]})");
    const Scene s = load_scene((dir / "scene.json").string());
    REQUIRE(s.surfaces.size() == 1);
    REQUIRE(s.surfaces[0].faces.size() == 2);
    REQUIRE(area(s.surfaces[0]) == Approx(1.5));
    // Errors name the OBJ file and its line, as for an OBJ scene.
    write(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n");
    write(dir / "bad.json", R"({"surfaces": [{"name": "m", "material": {}, "type": "mesh", "file": "bad.obj"}]})");
    REQUIRE_THROWS_WITH(load_scene((dir / "bad.json").string()), Catch::Contains("bad.obj:3: error: vertex index 3 out of range (2 vertices so far)"));
    write(dir / "empty.obj", "v 0 0 0\n");
    write(dir / "empty.json", R"({"surfaces": [{"name": "m", "material": {}, "type": "mesh", "file": "empty.obj"}]})");
    REQUIRE_THROWS_WITH(load_scene((dir / "empty.json").string()), Catch::Contains("empty.obj: error: no faces"));
}

TEST_CASE("View3D .vs3: S and O surfaces, names, subsurfaces as holes, combined surfaces", "[scene][vs3]") {
    test::TempDir dir;
    write(dir / "room.vs3",
          "T test room\nC encl=0 list=2 eps=1.e-6\nF 3\n! comment\n"
          "V 1 0 0 0\nV 2 2 0 0\nV 3 2 2 0\nV 4 0 2 0\nV 5 0.5 0.5 0\nV 6 1 0.5 0\nV 7 1 1 0\nV 8 0.5 1 0\n"
          "V 9 0 0 1\nV 10 2 0 1\nV 11 2 2 1\nV 12 0 2 1\nV 13 0.5 0.5 0.5 ! a blocker\nV 14 1 0.5 0.5\nV 15 1 1 0.5\n"
          "S 1 1 2 3 4 0 0 0.9 floor\nS 2 5 6 7 8 1 0 0.5 window ! subsurface of 1\nS 3 12 11 10 9 0 0 0.8 ceiling\n"
          "O 4 13 14 15 0 0 0 0.9 blocker\nEnd of data\n");
    const Scene s = load_scene((dir / "room.vs3").string());
    REQUIRE(s.surfaces.size() == 4);
    REQUIRE(s.find_surface("floor")->faces[0].holes.size() == 1);
    REQUIRE(area(*s.find_surface("floor")) == Approx(4 - 0.25));
    REQUIRE(s.find_surface("window")->material.rho == RGB(0.5));
    REQUIRE(s.find_surface("ceiling")->material.rho.x == Approx(0.2));
    REQUIRE(s.find_surface("blocker")->obstruction_only);
    REQUIRE(s.find_surface("blocker")->faces[0].outer.size() == 3);
    write(dir / "bad.vs3", "F 3\nV 1 0 0 0\nV 2 1 0 0\nS 1 1 2 3 0 0 0 0.9 x\n");
    REQUIRE_THROWS_WITH(load_scene((dir / "bad.vs3").string()), Catch::EndsWith("bad.vs3:4: error: vertex 3 is not defined (expected a V record before it)"));
}

TEST_CASE("View3D .vs3 format 3a: shape records give the same surfaces as format 3", "[scene][vs3]") {
    // Pinney & Bean's L-shaped room, in both of View3D's geometry formats.
    const std::string data = std::string(LAMBERT_SOURCE_DIR) + "/tests/data/";
    const Scene a = load_scene(data + "l_room_f3.vs3"), b = load_scene(data + "l_room_f3a.vs3");
    test::TempDir dir;
    REQUIRE(a.surfaces.size() == 8);
    REQUIRE(b.surfaces.size() == 8);
    for (std::size_t i = 0; i < a.surfaces.size(); ++i) {
        INFO("surface " << a.surfaces[i].name);
        REQUIRE(b.surfaces[i].name == a.surfaces[i].name);
        REQUIRE(b.surfaces[i].faces.size() == a.surfaces[i].faces.size());
        for (std::size_t f = 0; f < a.surfaces[i].faces.size(); ++f) {
            // The same loop, exactly, from some vertex on: same corners, same front side.
            const auto &p = a.surfaces[i].faces[f].outer, &q = b.surfaces[i].faces[f].outer;
            REQUIRE(p.size() == q.size());
            const auto start = std::find(q.begin(), q.end(), p[0]);
            REQUIRE(start != q.end());
            for (std::size_t k = 0; k < p.size(); ++k) REQUIRE(q[(start - q.begin() + k) % q.size()] == p[k]);
        }
    }

    // Off the axes: a 2 × 1 rectangle at azimuth 30° (east of north), tilt 60°, and a triangle.
    write(dir / "tilted.vs3", "F 3a\nS 1 R 0 0 0.5 panel\n1 2 3 30 60 2 1\nS 2 T 0 0 0.5 tri\n0 0 0 90 90 0 0 1 0 0 1\nE\n");
    const Scene t = load_scene((dir / "tilted.vs3").string());
    const Polygon &panel = t.surfaces[0].faces[0];
    const double a30 = kPi / 6, t60 = kPi / 3;
    const Vector3 n(std::sin(t60) * std::sin(a30), std::sin(t60) * std::cos(a30), std::cos(t60));
    REQUIRE(panel.outer[0] == Point3(1, 2, 3));  // the origin is the lower-left corner
    REQUIRE(panel.area() == Approx(2.0));
    REQUIRE(glm::length(glm::normalize(vector_area(panel.outer)) - n) < 1e-12);
    REQUIRE(panel.outer[3].z - panel.outer[0].z == Approx(std::sin(t60)));  // "up" rises by sin(tilt)
    const Polygon &tri = t.surfaces[1].faces[0];  // a wall facing east (+x): u runs to +y, v up
    REQUIRE(tri.outer[1] == Point3(0, 1, 0));
    REQUIRE(tri.outer[2] == Point3(0, 0, 1));
    REQUIRE(glm::normalize(vector_area(tri.outer)) == Vector3(1, 0, 0));

    auto error_of = [&](const std::string &text) {
        write(dir / "bad.vs3", text);
        try {
            load_scene((dir / "bad.vs3").string());
        } catch (const InputError &e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    CHECK_THAT(error_of("F 3a\nS 1 R 0 0 0.5 a\n0 0 0 0 90 1 1 7\nE\n"), Catch::Contains("bad.vs3:3: error: '7' after the geometry of surface 1"));
    CHECK_THAT(error_of("F 3a\nS 1 R 0 0 0.5 a\n0 0 0 0 90 1\n"), Catch::Contains("bad.vs3:2: error: the file ends before the geometry of surface 1"));
    CHECK_THAT(error_of("F 3a\nS 1 R 0 0 0.5 a\n0 0 x 0 90 1 1\n"), Catch::Contains("bad.vs3:3: error: 'x' where a finite number belongs"));
    CHECK_THAT(error_of("F 3a\nS 1 X 0 0 0.5 a\n0 0 0 0 90 1 1\n"), Catch::Contains("bad.vs3:2: error: shape 'X' (expected R, Q or T)"));
    CHECK_THAT(error_of("F 3a\nS 2 R 0 0 0.5 a\n0 0 0 0 90 1 1\n"), Catch::Contains("bad.vs3:2: error: surface 2 out of sequence (expected 1"));
    CHECK_THAT(error_of("F 3a\nS 1 R 0 0 0.5 a\n0 0 0 0 90 -1 1\n"), Catch::Contains("bad.vs3:2: error: rectangle -1"));
    CHECK_THAT(error_of("F 3a\nS 1 R 0 0 0.5 a\n1e308 0 0 180 90 1e308 1\n"), Catch::Contains("bad.vs3:3: error: '1e308' is too large (expected numbers below 1e75"));
    CHECK_THAT(error_of("F 3a\nV 1 0 0 0\n"), Catch::Contains("bad.vs3:2: error: a V record in format 3a"));
    CHECK_THAT(error_of("S 1 1 2 3 0 0 0 0.9 x\nF 3\n"), Catch::Contains("bad.vs3:1: error: a surface before the F line"));
    // A dart (not convex) is taken, as in format 3, and meshed as its triangles.
    write(dir / "dart.vs3", "F 3a\nS 1 Q 0 0 0.5 a\n0 0 0 0 0 0 0 2 0 0.5 0.5 0 2\n");
    REQUIRE(load_scene((dir / "dart.vs3").string()).surfaces[0].faces[0].area() == Approx(1.0));
}

TEST_CASE("mesh files: OFF and PLY are one surface", "[scene][mesh]") {
    test::TempDir dir;
    write(dir / "quad.off", "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 2 0\n4 0 1 2 3\n3 3 2 4\n");
    const Scene s = load_scene((dir / "quad.off").string());
    REQUIRE(s.surfaces.size() == 1);
    REQUIRE(s.surfaces[0].faces.size() == 2);
    REQUIRE(area(s.surfaces[0]) == Approx(1.5));
    write(dir / "scene.json", R"({"surfaces": [{"name": "m", "material": {"rho": 0.3}, "type": "mesh", "file": "quad.off"}]})");
    REQUIRE(area(load_scene((dir / "scene.json").string()).surfaces[0]) == Approx(1.5));
    write(dir / "garbage.ply", std::string("\x01\x02garbage\xff\xfe", 11));
    REQUIRE_THROWS_WITH(load_scene((dir / "garbage.ply").string()), Catch::Contains("garbage.ply:1: error: expected 'ply'"));

    // The same two faces as ASCII PLY, and as binary little- and big-endian PLY with an extra
    // vertex property and an extra element that are read past.
    const std::string header_tail = "element vertex 5\nproperty float x\nproperty float y\nproperty double z\nproperty uchar red\n"
                                    "element face 2\nproperty list uchar int vertex_indices\nelement extra 1\nproperty short s\nend_header\n";
    write(dir / "quad.ply", "ply\nformat ascii 1.0\ncomment hi\n" + header_tail +
                                "0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n0.5 2 0 1\n4 0 1 2 3\n3 3 2 4\n7\n");
    REQUIRE(area(load_scene((dir / "quad.ply").string()).surfaces[0]) == Approx(1.5));
    for (const bool big : {false, true}) {
        std::string body;
        auto put = [&](auto v) {
            char raw[sizeof v];
            std::memcpy(raw, &v, sizeof v);
            if (big) std::reverse(raw, raw + sizeof v);
            body.append(raw, sizeof v);
        };
        const double xy[5][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 2}};
        for (const auto &v : xy) put(float(v[0])), put(float(v[1])), put(0.0), put(std::uint8_t{1});
        put(std::uint8_t{4});
        for (int i : {0, 1, 2, 3}) put(std::int32_t(i));
        put(std::uint8_t{3});
        for (int i : {3, 2, 4}) put(std::int32_t(i));
        put(std::int16_t{7});
        write(dir / "bin.ply", std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") + " 1.0\n" + header_tail + body);
        REQUIRE(area(load_scene((dir / "bin.ply").string()).surfaces[0]) == Approx(1.5));
        write(dir / "short.ply", std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") + " 1.0\n" + header_tail +
                                     body.substr(0, body.size() - 5));
        REQUIRE_THROWS_WITH(load_scene((dir / "short.ply").string()), Catch::Contains("the binary data end early"));
    }
}
