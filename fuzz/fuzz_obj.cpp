// OBJ + MTL: the input is the OBJ text, then optionally a line "#MTL" and the text of fuzz.mtl
// (which the OBJ names with `mtllib fuzz.mtl`).
#include "fuzz_common.h"
#include "meshing/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const std::string_view all(reinterpret_cast<const char *>(data), size);
    const std::size_t split = all.find("\n#MTL\n");
    lambert::fuzz::write_scratch("fuzz.mtl", split == std::string_view::npos ? std::string_view() : all.substr(split + 6));
    const auto obj = lambert::fuzz::write_scratch("fuzz.obj", all.substr(0, split));
    return lambert::fuzz::expect_input_error_only([&] { lambert::load_obj_scene(obj); });
}
