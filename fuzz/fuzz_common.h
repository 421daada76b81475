// Shared by the fuzz targets (libFuzzer). The contract every parser keeps: any input either
// parses or throws InputError naming the place; anything else (another exception, a crash, a
// sanitizer report, a hang) is a finding. Parsers that read files get the input written to a
// per-process scratch directory first.
#pragma once

#include "core/error.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>

namespace lambert::fuzz {

inline std::filesystem::path scratch_dir() {
    static const std::filesystem::path dir = [] {
        auto d = std::filesystem::temp_directory_path() / ("lambert-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        return d;
    }();
    return dir;
}

inline std::filesystem::path write_scratch(const std::string &name, std::string_view bytes) {
    const auto path = scratch_dir() / name;
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return path;
}

/// Runs `parse`, accepting success or InputError only.
template <class F>
int expect_input_error_only(F &&parse) {
    try {
        parse();
    } catch (const InputError &) {
    }
    return 0;
}

}  // namespace lambert::fuzz
