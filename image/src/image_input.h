#pragma once
// Opening and reading images through OpenImageIO with reliefdf's guards for damaged and hostile files
// (docs/reliability.md): the height-map and colour-image loaders share them.
#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "image_signature.h"

namespace reliefdf {

/// `text` up to its first line break, trailing blanks removed; `fallback` when nothing is left.
std::string first_line(std::string text, const char* fallback = "unknown error");

/// Opens the image at `path` for reading. Throws reliefdf::Error with one line for a missing file, a
/// directory, a non-regular file, an OpenEXR or PNG file whose structure disagrees with its size
/// (exr_file_check.h, png_file_check.h), a file OpenImageIO cannot open, an empty image or a volume
/// image. Alpha stays unassociated (samples are returned as stored). With ImageReaders::Checked the
/// content picks the one reader (image_signature.h); content of no checked format, and files that
/// reader is known to decode past its buffers, are refused.
std::unique_ptr<OIIO::ImageInput> open_image_checked(const std::filesystem::path& path, ImageReaders readers);

/// Refuses (reliefdf::Error) an image of more than `max_pixels` pixels, or one whose header claims
/// more samples than any format can store in the file's bytes; before any pixel is allocated.
void check_claimed_size(const std::filesystem::path& path, const OIIO::ImageSpec& spec, std::size_t max_pixels);

/// Every channel of every pixel of subimage 0 as floats (integer formats scaled to [0, 1], no colour
/// transform), row-major and interleaved. Throws reliefdf::Error for a truncated or corrupt file,
/// also when the reader only records the error.
std::vector<float> read_all_channels(const std::filesystem::path& path, OIIO::ImageInput& in);

}  // namespace reliefdf
