// `lambert mesh SCENE [--max-edge H | --patches N] -o patches.ply [--csv patches.csv]`:
// subdivides the scene into patches (without a size, its faces as they are, as every other
// command meshes them) and writes them.
#include "cli/commands.h"
#include "core/error.h"
#include "meshing/patch_mesh.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace lambert::cli {

namespace {
struct MeshOptions {
    std::string scene;
    MeshFlags mesh;
    std::string output, csv;
    CommonOptions common;
};

void run_mesh(const MeshOptions &o) {
    const auto start = std::chrono::steady_clock::now();
    const Scene scene = load_scene(o.scene);
    if (!scene.has_emitter())
        std::fprintf(stderr, "%s: warning: no surface emits light (E = 0 everywhere); radiosity and path tracing need an emitter\n",
                     scene.source.c_str());
    const PatchMesh mesh = o.mesh.mesh(scene, o.common.quiet);
    write_patches_ply(o.output, mesh);
    if (!o.csv.empty()) write_patches_csv(o.csv, mesh);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!o.common.quiet) {
        std::size_t quads = 0;
        for (const Patch &p : mesh.patches) quads += !p.is_triangle();
        std::fprintf(stderr, "%s: %zu surfaces, %zu patches (%zu quads, %zu triangles), %zu vertices, max edge %g %s, %.2f s\n",
                     scene.source.c_str(), mesh.surfaces.size(), mesh.patches.size(), quads, mesh.patches.size() - quads,
                     mesh.vertices.size(), mesh.max_edge, scene.length_unit.c_str(), seconds);
        // Surface by surface, up to a screenful (a model of 10⁵ named surfaces printed 10⁵ lines).
        constexpr std::size_t kListed = 40;
        for (std::size_t k = 0; k < std::min(kListed, mesh.surfaces.size()); ++k) {
            const PatchSurface &s = mesh.surfaces[k];
            std::fprintf(stderr, "  %-20s %6u patches  area %.9g %s²%s\n", s.name.c_str(), s.patch_count, s.area,
                         scene.length_unit.c_str(), s.obstruction_only ? "  (obstruction only)" : "");
        }
        if (mesh.surfaces.size() > kListed)
            std::fprintf(stderr, "  ... and %zu more surfaces (--csv lists every patch with its surface)\n", mesh.surfaces.size() - kListed);
    }
}
}  // namespace

void register_mesh(CLI::App &app) {
    auto options = std::make_shared<MeshOptions>();
    auto *cmd = app.add_subcommand("mesh", "Subdivide a scene into patches and write them (PLY, and CSV with --csv)");
    cmd->add_option("scene", options->scene, "Built-in scene name or scene file")->required();
    add_mesh_flags(*cmd, options->mesh, " (default: faces as they are, as in the other commands)");
    cmd->add_option("-o,--output", options->output, "Patch mesh (.ply)")->required();
    cmd->add_option("--csv", options->csv, "Patch table id,surface,area,cx,cy,cz,nx,ny,nz (.csv)");
    add_common(*cmd, options->common);
    cmd->callback([options] { run_mesh(*options); });
}

}  // namespace lambert::cli
