// The colour-texture loader (color_image_loader.h).
#include "reliefdf/image/color_image_loader.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <utility>

#include "image_input.h"
#include "reliefdf/runtime/error.h"

namespace reliefdf {
namespace {

/// Whether the stored samples are sRGB-encoded: what the file says, else what its pixel type implies
/// (8- and 16-bit images are display-referred; float images are linear).
bool is_srgb_encoded(const OIIO::ImageSpec& spec) {
    const std::string space = spec.get_string_attribute("oiio:ColorSpace");
    if (!space.empty()) return OIIO::Strutil::iequals(space, "sRGB");
    return !spec.format.is_floating_point();
}

/// The sides load_color_image resamples a w × h image to.
std::pair<int, int> texture_sides(int w, int h, bool power_of_two) {
    if (!power_of_two) return {w, h};
    return {int(std::min(8192u, std::bit_ceil(unsigned(w)))), int(std::min(8192u, std::bit_ceil(unsigned(h))))};
}

}  // namespace

std::uint64_t color_image_peak_bytes(int width, int height, int channels, bool power_of_two) {
    const auto [tw, th] = texture_sides(width, height, power_of_two);
    const std::uint64_t source = std::uint64_t(width) * std::uint64_t(height), texels = std::uint64_t(tw) * std::uint64_t(th);
    const std::uint64_t per_source = 2 * std::uint64_t(std::max(channels, 1)) * sizeof(float) + 2 * 3 * sizeof(float);
    const std::uint64_t per_texel = 3 * 3 * sizeof(float) + (4 * sizeof(Rgb) + 2) / 3;
    return source * per_source + texels * per_texel;
}

ColorImage load_color_image(const std::filesystem::path& path, const ColorImageOptions& options) {
    auto in = open_image_checked(path, options.readers);
    const OIIO::ImageSpec spec = in->spec();
    check_claimed_size(path, spec, options.max_pixels);
    if (const std::uint64_t peak = color_image_peak_bytes(spec.width, spec.height, spec.nchannels, options.power_of_two);
        peak > options.max_bytes)
        throw Error("decoding " + quoted(path) + " (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) + ", " +
                    std::to_string(spec.nchannels) + " channels) needs about " + std::to_string((peak >> 20) + 1) +
                    " MiB, more than the " + std::to_string(options.max_bytes >> 20) + " MiB left under --max-memory");
    const std::vector<float> samples = read_all_channels(path, *in);
    const int nc = spec.nchannels, w = spec.width, h = spec.height;
    std::vector<float> rgb(std::size_t(w) * std::size_t(h) * 3);
    for (std::size_t p = 0; p < std::size_t(w) * std::size_t(h); ++p) {
        const float* px = &samples[p * std::size_t(nc)];
        for (int c = 0; c < 3; ++c) {
            const float v = px[nc >= 3 ? c : 0];
            if (!std::isfinite(v) || v < 0)
                throw Error("image " + quoted(path) + " has sample " + std::to_string(v) + " at pixel (" +
                            std::to_string(p % std::size_t(w)) + ", " + std::to_string(p / std::size_t(w)) +
                            "); a colour texture needs finite samples >= 0");
            rgb[p * 3 + std::size_t(c)] = v;
        }
    }
    OIIO::ImageBuf image(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::FLOAT), rgb.data());
    if (is_srgb_encoded(spec)) {
        OIIO::ImageBuf linear;
        if (!OIIO::ImageBufAlgo::colorconvert(linear, image, "sRGB", "linear"))
            throw Error("cannot convert " + quoted(path) + " to linear RGB: " + first_line(linear.geterror()));
        image = std::move(linear);
    }
    const auto [tw, th] = texture_sides(w, h, options.power_of_two);
    if (tw != w || th != h) {
        OIIO::ImageBuf resized;
        if (!OIIO::ImageBufAlgo::resize(resized, image, "", 0.0f, OIIO::ROI(0, tw, 0, th, 0, 1, 0, 3)))
            throw Error("cannot resize " + quoted(path) + ": " + first_line(resized.geterror()));
        image = std::move(resized);
    }
    std::vector<float> out(std::size_t(tw) * std::size_t(th) * 3);
    image.get_pixels(OIIO::ROI(0, tw, 0, th, 0, 1, 0, 3), OIIO::TypeDesc::FLOAT, out.data());
    std::vector<Rgb> pixels(std::size_t(tw) * std::size_t(th));
    for (std::size_t p = 0; p < pixels.size(); ++p)
        pixels[p] = {std::max(0.0f, out[p * 3]), std::max(0.0f, out[p * 3 + 1]), std::max(0.0f, out[p * 3 + 2])};  // filter ringing
    return ColorImage(tw, th, std::move(pixels));
}

}  // namespace reliefdf
