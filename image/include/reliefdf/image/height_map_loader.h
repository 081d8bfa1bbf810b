#pragma once
/// @file height_map_loader.h
/// @brief Reads height maps with OpenImageIO into normalised heights in [0,1]: by default the formats
/// of checked_image_formats() (image_readers.h), with ImageReaders::Any every format it reads.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "reliefdf/image/image_readers.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf {

/// What the file header says, before any pixel is read (lets callers apply memory guards first).
struct HeightMapInfo {
    int width = 0, height = 0, channels = 0;
    std::string format;      ///< OIIO format name, e.g. "png".
    std::string pixel_type;  ///< e.g. "uint8", "uint16", "float".
};

struct HeightMapOptions {
    /// Channel to read; unset = luminance (Rec. 709) of RGB(A), channel 0 otherwise.
    std::optional<int> channel;
    /// Resample to this size (OIIO's default filtered resize), heights clamped back to [0,1].
    std::optional<std::pair<int, int>> resize;
    /// Largest source image (width*height) the loader will allocate for.
    std::size_t max_pixels = std::size_t(1) << 30;
    /// Which reader opens the file (image_readers.h): by default only the one its signature names.
    ImageReaders readers = ImageReaders::Checked;
};

struct HeightMap {
    int width = 0, height = 0;
    std::vector<float> heights;  ///< Row-major, row 0 = image row 0 (j = 0); 1 = top of the relief.
    HeightMapInfo source;
};

/// Whether load_height_map reads Rec. 709 luminance (RGB(A) without an explicit channel) rather than
/// one channel.
inline bool reads_luminance(const HeightMapInfo& source, const HeightMapOptions& options) {
    return !options.channel && source.channels >= 3;
}

/// Throws reliefdf::Error with a one-line message on a missing, unreadable, corrupt, empty or
/// volumetric image, a channel out of range, or a NaN/Inf/out-of-[0,1] sample.
HeightMapInfo probe_height_map(const std::filesystem::path& path, ImageReaders readers = ImageReaders::Checked);
HeightMap load_height_map(const std::filesystem::path& path, const HeightMapOptions& options = {});

/// The element types of height samples held in memory (a numpy array in the Python package).
enum class SampleType { UInt8,
                        UInt16,
                        Float32,
                        Float64 };

/// Heights in [0, 1] from `count` samples of `type` at `samples`, row-major in rows `width` long, read
/// as load_height_map reads an image of that pixel type: integers scaled to [0, 1] by OpenImageIO's
/// conversion (v / 255, v / 65535), floats taken as they are; every height checked as an image's are.
/// @param what names the samples in the message, e.g. "heights".
/// @note Throws reliefdf::Error with one line on a NaN/Inf or out-of-[0, 1] sample.
std::vector<float> normalised_heights(const void* samples, std::size_t count, SampleType type, int width, const std::string& what);

/// Depths in texels for a relief of `depth_texels`: depth = R*(1-h), or R*h when `invert`
/// (the image stores depth, 1 = deepest, as relief-mapping tools do).
std::vector<float> heights_to_depths(const std::vector<float>& heights, double depth_texels, bool invert);

/// The bake metadata (Volume::bake; keys in volume_schema.h) that records how an image became
/// heights: `invert`, the channel read (an index, or "luminance" for RGB(A) without an explicit
/// channel, as load_height_map reads it) and the source's size before any resize.
Parameters source_parameters(const HeightMapInfo& source, const HeightMapOptions& options, bool invert);

}  // namespace reliefdf
