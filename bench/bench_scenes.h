// The scenes of the radiosity benchmarks (bench_hierarchical, bench_stochastic), generated and
// deterministic, no files but the bunny's:
//  - room_scene(N): a room 8 × 6 × 3 m lit by two ceiling panels, with K ≈ √N / 4 objects on a
//    grid over its floor (spheres, tables on four legs, cabinets, columns), every surface
//    tessellated into triangles, a quarter of them the room's shell;
//  - bunny_scene: the Stanford bunny (read_bunny, as bench/fetch_bunny.sh writes it) 1.2 m tall
//    in the same room, each triangle split 1 → 4 at its edges' midpoints `splits` times, the
//    shell a third as many triangles.
#pragma once

#include "meshing/scene.h"

#include <string>
#include <vector>

namespace lambert::bench {

/// The furnished room of about `n` triangles.
Scene room_scene(std::size_t n);
/// The bunny's triangles from an OBJ (v and f lines); degenerate triangles of the scan (zero
/// area) are left out. Exits with a message naming the file if it cannot be read.
std::vector<Polygon> read_bunny(const std::string &path);
/// The bunny in the room, each triangle split into four `splits` times.
Scene bunny_scene(const std::vector<Polygon> &bunny, int splits);

}  // namespace lambert::bench
