// Lambert JSON scenes, validation included (parse_scene_json).
#include "fuzz_common.h"
#include "meshing/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char *>(data), size);
    return lambert::fuzz::expect_input_error_only([&] { lambert::parse_scene_json(text, "fuzz.json", lambert::fuzz::scratch_dir()); });
}
