// The smallest complete use of the library: load a scene, mesh it into patches, compute the
// form-factor matrix, solve radiosity, and print what each surface radiates.
//
//   build/examples/minimal [SCENE] [MAX_EDGE]      (default: the built-in Cornell box, 100 mm)
//
// Every stage is one call, and each stage's result is a plain value the next one takes.
#include "core/error.h"
#include "core/ray_scene.h"
#include "formfactor/formfactor.h"
#include "meshing/patch_mesh.h"
#include "meshing/scene.h"
#include "radiosity/radiosity.h"

#include <cstdio>
#include <exception>
#include <string>

using namespace lambert;

int main(int argc, char **argv) try {
    const std::string name = argc > 1 ? argv[1] : "cornell";
    const double max_edge = argc > 2 ? std::stod(argv[2]) : 100.0;

    // 1. A scene: a built-in name or a file (.json, .obj, .vs3, .ply, .off, .stl). The loaders
    //    validate it, so a bad file is an InputError naming the file and the place in it.
    const Scene scene = load_scene(name);

    // 2. Patches: no patch edge longer than max_edge (scene units); patches of touching surfaces
    //    share vertices. Radiating patches come first, ordered by surface.
    const PatchMesh mesh = mesh_scene(scene, {.max_edge = max_edge});

    // 3. Visibility: an Embree BVH over the patches, behind the Visibility interface.
    const RayScene rays(mesh.vertices, mesh.index_quads());

    // 4. Form factors: F_ij with an error for every entry (here the default method, `hybrid`:
    //    exact unoccluded factors times a visible fraction from shadow rays). Same seed, same
    //    matrix for any thread count.
    const formfactor::FormFactors F = formfactor::compute(mesh, rays, {.method = formfactor::Method::hybrid, .progress = false});

    // 5. Radiosity: (I − ρF) B = E per RGB channel, B in W/m².
    const radiosity::System system = radiosity::make_system(mesh, F);
    const radiosity::Solution solution = radiosity::solve(system, {.solver = "direct"});
    std::printf("%s: %zu patches, solved by %s, relative residual %.2g\n", scene.name.c_str(), mesh.patches.size(),
                solution.solver.c_str(), radiosity::relative_residual(system, solution.B));

    // 6. Results: each surface's area-weighted mean radiosity, and the energy balance in W.
    for (const PatchSurface &surface : mesh.surfaces) {
        if (surface.obstruction_only) continue;
        RGB sum(0.0);
        for (std::uint32_t i = surface.first_patch; i < surface.first_patch + surface.patch_count; ++i)
            for (int c = 0; c < 3; ++c) sum[c] += mesh.patches[i].area * solution.B(i, c);
        const RGB B = sum / surface.area;
        std::printf("  %-12s B = (%.4g, %.4g, %.4g) W/m^2\n", surface.name.c_str(), B.r, B.g, B.b);
    }
    const double m2 = scene.meters_per_unit * scene.meters_per_unit;
    const radiosity::EnergyBalance e = radiosity::energy_balance(system, solution.B, m2);
    std::printf("emitted %.6g W, absorbed %.6g W, escaped %.6g W (red channel)\n", e.emitted.r, e.absorbed.r, e.escaped.r);
    return 0;
} catch (const std::exception &e) {
    std::fprintf(stderr, "%s\n", e.what());  // InputError reads "where: error: what was expected"
    return 1;
}
