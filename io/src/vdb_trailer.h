#pragma once
/// @file vdb_trailer.h
/// @brief The integrity trailer reliefdf appends to every .vdb it writes, and its verification; and the
/// file UUID reliefdf puts into OpenVDB's header before the trailer is computed.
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

/// OpenVDB 10.0.1's stream header: magic (8 bytes), file format version, library major and minor
/// version (4 each), the has-grid-offsets flag (1), then the file UUID as 36 ASCII characters, as
/// boost::uuids formats it (8-4-4-4-12 lower-case hex digits).
inline constexpr std::size_t kVdbUuidOffset = 21;
inline constexpr std::size_t kVdbUuidChars = 36;

/// Replaces the file UUID in the header of `stream` (a complete OpenVDB stream, without trailer) by the
/// version-8 UUID (RFC 9562) made of the first 16 bytes of the SHA-256 of the stream's other bytes, so
/// that the same grids and metadata always give the same bytes. OpenVDB 10.0.1 draws a random UUID for
/// every stream it writes and offers no way to set it. `written` is the UUID the archive reports it wrote
/// (Archive::getUniqueTag); throws Error when the header does not hold it where kVdbUuidOffset says.
void replace_vdb_uuid(std::string& stream, std::string_view written);

/// Checks the trailer at the end of `file`. Returns nullopt when the file does not end in the trailer
/// magic (another tool's file, or reliefdf's before the trailer). Throws Error naming `path` when it
/// does, or nearly does, but anything else disagrees: a damaged file.
std::optional<VdbTrailer> verify_vdb_trailer(std::string_view file, const std::filesystem::path& path);

}  // namespace reliefdf::detail
