// PLY, OFF and STL through the mesh loader (PLY and OFF by our readers, STL by OpenMesh): the
// first byte picks the format.
#include "fuzz_common.h"
#include "meshing/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    if (size == 0) return 0;
    static const char *const extensions[] = {".ply", ".off", ".stl"};
    const std::string name = std::string("fuzz") + extensions[data[0] % 3];
    const auto path = lambert::fuzz::write_scratch(name, std::string_view(reinterpret_cast<const char *>(data) + 1, size - 1));
    return lambert::fuzz::expect_input_error_only([&] { lambert::load_mesh_faces(path); });
}
