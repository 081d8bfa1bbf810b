#pragma once
/// @file volume_io.h
/// @brief Reading and writing baked volumes as OpenVDB grids (.vdb) or an OpenEXR flipbook atlas (.exr).
///
/// Both layouts are specified in README.md ("File formats"). In short:
///  - .vdb: one openvdb::FloatGrid per variant, named after it; index (i,j,k) = voxel (i,j,k); the
///    transform maps index space to texel space (voxel size 1, 1, R/D, voxel centres at
///    (i+0.5, j+0.5, (k+0.5)R/D)); metadata on every grid (kMeta* in volume_schema.h).
///  - .exr: single-part scanline image, one FLOAT (or HALF) channel per variant named after it; slice k
///    is the W x H tile at column k mod cols, row k div cols, cols = ceil(sqrt(D)), rows = ceil(D/cols);
///    unused tiles hold 0; the metadata as "reliefdf:*" header attributes.
/// Every .vdb ends in an 88-byte integrity trailer (shape, length, SHA-256) that other tools ignore.
/// Writes are atomic (temporary file in the target directory + rename). Reads validate every field and
/// size and throw reliefdf::Error with a one-line message on anything malformed.

#include <filesystem>
#include <optional>
#include <string_view>

#include "reliefdf/runtime/volume.h"
#include "reliefdf/runtime/volume_schema.h"  // the metadata names both formats store

namespace reliefdf {

enum class VolumeFormat { Vdb,
                          Exr };
/// The format named by a path's extension (.vdb / .exr, case-insensitive), or nullopt.
std::optional<VolumeFormat> volume_format_from_path(const std::filesystem::path& path);

struct VolumeWriteOptions {
    /// Store 16-bit floats (VDB: saveFloatAsHalf; EXR: HALF channels). Each grid value is stored as
    /// the largest half at or below it, so that a lower bound of the free length stays one (round to
    /// nearest would raise up to half the values by up to 2^-11 of themselves). The surface samples and
    /// the horizon map stay 32-bit.
    bool half = false;
};

/// The largest 16-bit float at or below `value` (which must lie within the half range): what
/// VolumeWriteOptions::half stores for it.
float half_at_most(float value);

/// Writes `volume` in the format named by the extension of `path`. Throws reliefdf::Error.
void write_volume(const Volume& volume, const std::filesystem::path& path, const VolumeWriteOptions& options = {});
struct VolumeReadOptions {
    /// Also read .vdb files that carry no reliefdf integrity trailer: other tools' files, and
    /// reliefdf's own from before the trailer. OpenVDB 10.0.1 then parses bytes nobody checked, and a
    /// damaged file can crash it or make it allocate gigabytes (README "Reliability").
    bool allow_unverified_vdb = false;
};

/// Reads a volume written by write_volume (format from the extension). Throws reliefdf::Error.
/// A .vdb must end in the integrity trailer write_volume appends (unless options say otherwise); its
/// SHA-256 is checked before OpenVDB parses a byte. Grids named as earlier files named them read under
/// their current names (canonical_grid_name() of volume_schema.h).
Volume read_volume(const std::filesystem::path& path, const VolumeReadOptions& options = {});

/// Atlas layout of the EXR flipbook for D slices.
struct AtlasLayout {
    int cols = 1, rows = 1;
};
AtlasLayout atlas_layout(int slices);

/// Largest voxel count a reader accepts (guards against allocation bombs in malformed headers).
inline constexpr std::size_t kMaxReadableVoxels = std::size_t(1) << 32;

}  // namespace reliefdf
