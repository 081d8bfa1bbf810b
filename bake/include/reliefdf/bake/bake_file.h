#pragma once
/// @file bake_file.h
/// @brief Height map file → volume file: the whole of `reliefdf bake` for one input, as a library call.
/// The CLI, its batch and manifest forms and the Python package's bake_file all go through it, so a
/// file is baked, guarded, recorded and skipped in exactly one way.
///
/// Errors: a bad option value or combination throws std::invalid_argument (the CLI's usage errors,
/// exit 2; Python's ValueError); a missing, unreadable or invalid file, an unwritable output and the
/// size guards throw reliefdf::Error (exit 1). Messages are one line. Nothing is written on failure:
/// the output is replaced atomically (atomic_file.h) or left as it was.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/image/image_readers.h"
#include "reliefdf/io/volume_io.h"
#include "reliefdf/runtime/horizon_map.h"
#include "reliefdf/runtime/option_range.h"
#include "reliefdf/runtime/volume.h"
#include "reliefdf/runtime/wrap.h"

namespace reliefdf {

/// This machine's physical memory in bytes (the default of FileBakeOptions::max_memory_bytes), or
/// 2^60 if unknown.
std::uint64_t physical_memory_bytes();

/// The largest value each option of bake_file accepts (the CLI's flags take the same ranges).
inline constexpr int kMaxBakeSlices = 4096;
inline constexpr int kMaxBakeChannel = 1023;
inline constexpr int kMaxBakeResize = 65536;  ///< per side

/// The ranges of the numeric options: the CLI's bake flags and the Python package's keywords take
/// these. bake_volume checks the options itself; these are the ranges the front ends promise.
inline constexpr OptionRange<int> kSlicesRange{1, kMaxBakeSlices};
inline constexpr OptionRange<double> kDepthRange{1e-6, kMaxDepthTexels};
inline constexpr OptionRange<int> kChannelRange{0, kMaxBakeChannel};
inline constexpr OptionRange<int> kResizeSideRange{1, kMaxBakeResize};
inline constexpr OptionRange<std::uint64_t> kMaxVoxelsRange{1, kMaxReadableVoxels};
inline constexpr OptionRange<int> kLateralSubdivisionRange{1, 8};
inline constexpr OptionRange<double> kInterpolateSlicesRange{0.0, 1e6};
inline constexpr OptionRange<double> kMaxAngleRange{1.0, 89.0};  ///< degrees
inline constexpr OptionRange<int> kDirectionsRange{1, 65536};
inline constexpr OptionRange<int> kConesRange{0, 1024};
inline constexpr OptionRange<int> kConeSectorsRange{1, 64};
inline constexpr OptionRange<int> kHorizonSectorsRange{kMinHorizonSectors, kMaxHorizonSectors};
inline constexpr OptionRange<double> kHorizonMinElevationRange{0.1, 89.0};  ///< degrees

struct FileBakeOptions {
    /// Variant, slices, the Donnelly method and knobs, refined and cone options, the horizon map and
    /// the progress callback. bake_file sets depth_texels, source and source_parameters itself: their
    /// values here are ignored.
    BakeOptions bake;
    /// Relief depth R in texels; unset = max(width, height) / 16 of the (resized) image.
    std::optional<double> depth;
    /// Resample the image to width × height first, each in [1, kMaxBakeResize].
    std::optional<std::pair<int, int>> resize;
    /// Image channel to read, in [0, kMaxBakeChannel]; unset = luminance of RGB(A), else channel 0.
    std::optional<int> channel;
    /// The image stores depth (1 = deepest) instead of height.
    bool invert = false;
    WrapMode wrap = WrapMode::Repeat;
    /// Store 16-bit floats (VolumeWriteOptions::half): .vdb and .exr outputs only.
    bool half = false;
    /// A .ktx2 output's bits per grid value, 8, 16 or 32 (VolumeWriteOptions::bits); 0 = kDefaultKtx2Bits.
    /// Only .ktx2 outputs take it.
    int bits = 0;
    /// Refuse source images (pixels) and volumes (voxels of all grids) larger than this; at least 1.
    std::uint64_t max_voxels = std::uint64_t(1) << 30;
    /// Refuse bakes whose estimated peak memory (bake_peak_bytes plus the decoded image) exceeds this
    /// many bytes; at least 1 MiB.
    std::uint64_t max_memory_bytes = physical_memory_bytes();
    /// Bake even when the output is up to date.
    bool force = false;
    /// Which reader opens the input (image_readers.h); it does not change the bytes written.
    ImageReaders readers = ImageReaders::Checked;
};

/// What bake_file did.
struct FileBakeResult {
    /// The output already recorded this input's and these options' hashes (and the input's file
    /// name), so it was left untouched.
    bool up_to_date = false;
    VolumeShape shape;               ///< of the volume written (or found up to date)
    std::vector<std::string> grids;  ///< its grid names, in file order
    double seconds = 0;              ///< wall time of the call
};

/// The canonical serialisation of every option that changes the bytes bake_file writes (and the
/// reliefdf version): a JSON object with sorted keys. Thread counts, limits, `force` and the
/// progress callback are not part of it. Its SHA-256 is the output's kBakeOptionsSha256.
std::string canonical_bake_options(const FileBakeOptions& options);

/// Throws std::invalid_argument, with the message bake_file would give, when `options` holds a value
/// out of its range or a combination bake_file refuses; bake_file runs it first. Lets a caller check a
/// batch's options before any work. (bake_volume's own checks, e.g. max_angle_deg, still follow.)
void check_file_bake_options(const FileBakeOptions& options);

/// Throws std::invalid_argument, with the message bake_file would give, when `output` names no volume
/// format (kVolumeExtensions) or one that `options` cannot be stored in: `half` with a .ktx2, `bits`
/// with a .vdb or .exr. bake_file runs it first; a batch runs it for every output before any bake.
void check_output_format(const std::filesystem::path& output, const FileBakeOptions& options);

/// The source of a bake, as the size guards count it.
struct BakeSource {
    std::string name;           ///< as their messages call it: "image 'rocks.png'", "heights"
    int width = 0, height = 0;  ///< its samples, before any resize: held to max_voxels too
    std::uint64_t bytes = 0;    ///< the memory its samples take while the bake runs (decoded, resized, copied)
};

/// How the size guards' messages name the two limits: the CLI's flags, or a caller's own keywords.
struct SizeGuardNames {
    std::string_view max_voxels = "--max-voxels";
    std::string_view max_memory = "--max-memory";
};

/// bake_file's size guards, for a bake of width × height samples from any source: throws
/// reliefdf::Error when the source's pixels or the volume's voxels (every grid, cone maps included,
/// and a horizon map's values) exceed options.max_voxels, or when the estimated peak memory,
/// source.bytes plus bake_peak_bytes(width, height, options.bake), exceeds options.max_memory_bytes.
/// It counts from the sizes alone and allocates nothing, so a caller runs it before it allocates.
void check_bake_sizes(const FileBakeOptions& options, int width, int height, const BakeSource& source,
                      const SizeGuardNames& names = {});

/// Bakes the height map `input` (a format of image_readers.h) into `output` (.vdb, .exr or .ktx2, by its
/// extension), as `reliefdf bake input -o output` does: options checked, output location checked,
/// image probed and held to max_voxels and max_memory_bytes, loaded, baked and written atomically.
/// The volume records Volume::source = input's file name and, in its bake metadata, the SHA-256 of
/// the input's bytes (kBakeInputSha256) and of canonical_bake_options (kBakeOptionsSha256). Unless
/// options.force, an existing output that reads back with the same three is left as it is
/// (FileBakeResult::up_to_date); one that does not read (damaged, another tool's) is rebaked. The
/// bytes written are a function of the input bytes, its file name and the options only (no path, time
/// or thread count), in both formats.
/// Safe to call from several threads at once for different outputs.
FileBakeResult bake_file(const std::filesystem::path& input, const std::filesystem::path& output,
                         const FileBakeOptions& options);

}  // namespace reliefdf
