#pragma once
/// @file color_image_loader.h
/// @brief Reads a colour texture with OpenImageIO (the formats of image_readers.h) into the linear RGB image
/// the texture filters take (reliefdf/runtime/texture/), with the same guards against damaged and hostile
/// files as the height-map loader.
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
};

/// Linear RGB of the image at `path`. One channel is grey; two are grey and alpha (alpha ignored);
/// three or more are RGB(A). Integer images and images tagged sRGB are converted from sRGB to
/// linear; float images tagged linear (OpenEXR) are taken as stored. Throws reliefdf::Error with one
/// line for anything the height-map loader refuses, and a non-finite or negative sample.
ColorImage load_color_image(const std::filesystem::path& path, const ColorImageOptions& options = {});

}  // namespace reliefdf
