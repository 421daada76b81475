// The only translation unit that includes OpenImageIO.
#include "core/image.h"

#include "core/error.h"
#include "core/output_file.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>

namespace lambert {

double linear_to_srgb(double v) {
    v = std::clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

namespace {
std::string lower_extension(const std::filesystem::path &path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    return ext;
}
}  // namespace

void write_image(const std::filesystem::path &path, const Image &image, const ToneMap &tone) {
    const std::string ext = lower_extension(path);
    if (ext != ".exr" && ext != ".png" && ext != ".hdr")
        throw InputError(path.string(), "unknown image extension '" + ext + "' (expected .exr, .png or .hdr)");
    OutputFile out(path);
    auto writer = OIIO::ImageOutput::create(out.temp_path().string());
    if (!writer) throw InputError(path.string(), "cannot create image writer: " + OIIO::geterror());

    const bool png = ext == ".png", hdr = ext == ".hdr";
    const int channels = (png || hdr) ? std::min(image.channels, 3) : image.channels;
    OIIO::ImageSpec spec(image.width, image.height, channels, png ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
    if (!png && !hdr && !image.channel_names.empty()) spec.channelnames = image.channel_names;
    if (ext == ".exr") spec.attribute("compression", "zip");
    // No DateTime (OpenImageIO would stamp the current time): the same result, the same bytes.
    spec.attribute("DateTime", "");
    for (const auto &[name, value] : image.attributes) spec.attribute(name, value);
    if (!writer->open(out.temp_path().string(), spec))
        throw InputError(path.string(), "cannot open for writing: " + writer->geterror());

    bool ok;
    if (png) {
        std::vector<unsigned char> bytes(static_cast<std::size_t>(image.width) * image.height * channels);
        for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x)
                for (int c = 0; c < channels; ++c) {
                    const double v = linear_to_srgb(tone.exposure * image.at(x, y, c));
                    bytes[(static_cast<std::size_t>(y) * image.width + x) * channels + c] =
                        static_cast<unsigned char>(std::lround(255.0 * v));
                }
        ok = writer->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    } else if (channels != image.channels) {
        std::vector<float> rgb(static_cast<std::size_t>(image.width) * image.height * channels);
        for (std::size_t p = 0; p < static_cast<std::size_t>(image.width) * image.height; ++p)
            for (int c = 0; c < channels; ++c) rgb[p * channels + c] = image.pixels[p * image.channels + c];
        ok = writer->write_image(OIIO::TypeDesc::FLOAT, rgb.data());
    } else {
        ok = writer->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
    }
    if (!ok || !writer->close()) throw InputError(path.string(), "write failed: " + writer->geterror());
    out.commit();
}

Image read_image(const std::filesystem::path &path) {
    auto reader = OIIO::ImageInput::open(path.string());
    if (!reader) throw InputError(path.string(), "cannot read image: " + OIIO::geterror());
    const OIIO::ImageSpec &spec = reader->spec();
    Image image(spec.width, spec.height, spec.nchannels);
    image.channel_names.assign(spec.channelnames.begin(), spec.channelnames.end());
    if (!reader->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
        throw InputError(path.string(), "cannot decode image: " + reader->geterror());
    reader->close();
    return image;
}

}  // namespace lambert
