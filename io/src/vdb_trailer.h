#pragma once
/// @file vdb_trailer.h
/// @brief The integrity trailer reliefdf appends to every .vdb it writes, and its verification.
///
/// OpenVDB 10.0.1's reader trusts the structure of the bytes it parses: one flipped bit can make it
/// write out of bounds or allocate gigabytes (fixed upstream later, OpenVDB PR #1703). The trailer lets
/// the reader prove, before OpenVDB sees a byte, that the file is exactly what a reliefdf writer
/// produced. OpenVDB, pyopenvdb and oiiotool ignore bytes after the last grid, so the file stays an
/// ordinary .vdb for every other tool.
///
/// Layout (docs/file-format.md), 88 bytes, integers little-endian:
///   0  u32  trailer version (1)
///   4  u32  number of grids in the payload (variants and the surface)
///   8  u64  payload length: the bytes before the trailer
///  16  u32  width, u32 height, u32 slices, u32 zero
///  32  f64  depth_texels (IEEE 754 binary64)
///  40  32   SHA-256 of the payload followed by trailer bytes 0..39
///  72  16   magic "RELIEFDF-TRAILER"
/// @note A checksum detects damage, not forgery: anyone can compute it for crafted bytes.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "reliefdf/runtime/volume.h"

namespace reliefdf::detail {

inline constexpr std::size_t kVdbTrailerBytes = 88;

/// What a verified trailer vouches for.
struct VdbTrailer {
    std::uint64_t payload_bytes = 0;
    std::uint32_t grid_count = 0;
    VolumeShape shape;
};

/// The trailer for `payload` (the complete OpenVDB stream) holding `grid_count` grids of `shape`.
std::string encode_vdb_trailer(std::string_view payload, const VolumeShape& shape, std::uint32_t grid_count);

/// Checks the trailer at the end of `file`. Returns nullopt when the file does not end in the trailer
/// magic (another tool's file, or reliefdf's before the trailer). Throws Error naming `path` when it
/// does, or nearly does, but anything else disagrees: a damaged file.
std::optional<VdbTrailer> verify_vdb_trailer(std::string_view file, const std::filesystem::path& path);

}  // namespace reliefdf::detail
