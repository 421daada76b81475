// View3D .vs3 input files.
#include "fuzz_common.h"
#include "meshing/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const auto path = lambert::fuzz::write_scratch("fuzz.vs3", std::string_view(reinterpret_cast<const char *>(data), size));
    return lambert::fuzz::expect_input_error_only([&] { lambert::load_vs3_scene(path); });
}
