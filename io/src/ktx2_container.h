#pragma once
/// @file ktx2_container.h
/// @brief (internal) The KTX 2.0 container (Khronos KTX File Format Specification 2.0) as reliefdf
/// writes and reads it: one uncompressed 3D texture of one level, in one of three one-channel
/// formats, with key/value data. What the container holds for a volume (the JSON, the grids'
/// order, the quantisation) is ktx2_format.cpp's; this file only knows the container's layout, and
/// its reader checks every length, offset and count of it against the file before using it.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace reliefdf::detail {

/// The 12 bytes a KTX 2.0 file starts with: «KTX 20»\r\n\x1A\n.
inline constexpr std::string_view kKtx2Identifier{"\xABKTX 20\xBB\r\n\x1A\n", 12};

/// A texel format reliefdf writes: one channel (red) of 8, 16 or 32 bits.
struct Ktx2TexelFormat {
    int bits = 0;                 ///< 8, 16 or 32
    std::uint32_t vk_format = 0;  ///< VK_FORMAT_R8_UNORM (9), R16_SFLOAT (76), R32_SFLOAT (100)
    std::string_view name;        ///< "R8_UNORM", "R16_SFLOAT", "R32_SFLOAT"
    std::uint32_t bytes() const { return std::uint32_t(bits / 8); }
};

/// The format of `bits` (8, 16 or 32); nullptr for any other value.
const Ktx2TexelFormat* ktx2_texel_format(int bits);

/// A texture to write: pixel_width x pixel_height x pixel_depth texels of `format`, x fastest, then
/// y, then z, little-endian, in `level` (exactly width * height * depth * format.bytes() bytes).
struct Ktx2Texture {
    Ktx2TexelFormat format;
    std::uint32_t width = 0, height = 0, depth = 0;
    /// Key/value entries by key (std::map: sorted by code point, as the specification asks).
    std::map<std::string, std::string> key_values;
};

/// Writes the file: header, index, level index, the Basic Data Format Descriptor of the format,
/// the key/value data (each value padded to 4 bytes), then the level at a 4-byte boundary.
void write_ktx2_container(std::ostream& out, const Ktx2Texture& texture, std::string_view level);

/// A file read back: the texture's description and views into the file's bytes.
struct Ktx2View {
    Ktx2Texture texture;  ///< key_values holds copies of the entries
    std::string_view level;
};

/// Parses `bytes`, the whole file at `path`, as a texture write_ktx2_container can have written
/// (any order of sections and any padding the specification allows, other key/value entries
/// included): a 3D texture (width, height and depth at least 1, no layers, one face, one level) of
/// a Ktx2TexelFormat with its DFD, without supercompression. Every offset and length is checked
/// against the file's size before it is used. Throws Error naming the file otherwise.
Ktx2View parse_ktx2_container(std::string_view bytes, const std::filesystem::path& path);

}  // namespace reliefdf::detail
