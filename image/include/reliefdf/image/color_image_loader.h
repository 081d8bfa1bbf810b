#pragma once
/// @file color_image_loader.h
/// @brief Reads a colour texture with OpenImageIO (the formats of image_readers.h) into the linear RGB image
/// the texture filters take (reliefdf/runtime/texture/), with the same guards against damaged and hostile
/// files as the height-map loader.
#include <cstdint>
#include <filesystem>

#include "reliefdf/image/image_readers.h"
#include "reliefdf/runtime/texture/color_image.h"

namespace reliefdf {

struct ColorImageOptions {
    /// Largest source image (width * height) the loader will allocate for.
    std::size_t max_pixels = std::size_t(1) << 26;
    /// Resample each side up to the next power of two (OpenImageIO's default filtered resize), as
    /// MipPyramid needs; sides are capped at 8192.
    bool power_of_two = true;
    /// Which reader opens the file (image_readers.h): by default only the one its signature names.
    ImageReaders readers = ImageReaders::Checked;
    /// Refuse an image whose decoding needs more bytes than this at its peak, by an upper estimate
    /// from its header (color_image_peak_bytes) before any pixel is read.
    std::uint64_t max_bytes = UINT64_MAX;
};

/// An upper estimate of the bytes load_color_image holds at its peak for a width × height image of
/// `channels` channels, the MipPyramid built from its result included: per source pixel its samples
/// as decoded and as floats, and two RGB float copies; per texel of the resampled image its RGB
/// floats three times, and the pyramid's 4/3 of its texels.
std::uint64_t color_image_peak_bytes(int width, int height, int channels, bool power_of_two);

/// Linear RGB of the image at `path`. One channel is grey; two are grey and alpha (alpha ignored);
/// three or more are RGB(A). Integer images and images tagged sRGB are converted from sRGB to
/// linear; float images tagged linear (OpenEXR) are taken as stored. Throws reliefdf::Error with one
/// line for anything the height-map loader refuses, and a non-finite or negative sample.
ColorImage load_color_image(const std::filesystem::path& path, const ColorImageOptions& options = {});

}  // namespace reliefdf
