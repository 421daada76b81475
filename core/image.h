// Images: float pixels, interleaved channels, row-major from the top-left.
// Linear EXR is the truth; PNG is a tone-mapped, sRGB-encoded view of it; HDR is Radiance RGBE.
// Reading and writing go through OpenImageIO (included only by image_io.cpp). Writes are atomic:
// a temporary file beside the target, renamed when complete.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace lambert {

struct Image {
    int width = 0, height = 0, channels = 3;
    std::vector<float> pixels;                // #height·#width·#channels
    std::vector<std::string> channel_names;   // empty: R, G, B (, A, then extra)
    std::vector<std::pair<std::string, std::string>> attributes;  // EXR metadata, e.g. lambert:partial

    Image() = default;
    Image(int w, int h, int c = 3)
        : width(w), height(h), channels(c), pixels(static_cast<std::size_t>(w) * h * c, 0.f) {}
    float &at(int x, int y, int c) {
        return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c];
    }
    float at(int x, int y, int c) const {
        return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c];
    }
};

struct ToneMap {
    double exposure = 1.0;  // linear multiplier applied before clamping to [0, 1]
};

/// Writes .exr (linear float), .png (tone-mapped sRGB, 8 bit) or .hdr, chosen by extension.
/// Throws InputError naming the path when the extension is unknown or the write fails.
void write_image(const std::filesystem::path &path, const Image &image, const ToneMap &tone = {});
/// Reads any format OpenImageIO knows, as float. Throws InputError naming the path on failure.
Image read_image(const std::filesystem::path &path);

/// The sRGB transfer function (IEC 61966-2-1) for a linear value in [0, 1].
double linear_to_srgb(double linear);

}  // namespace lambert
