// The KTX 2.0 container: header, index, level index, Basic Data Format Descriptor, key/value data
// and one level, written and checked field by field.
#include "ktx2_container.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <optional>

#include "reliefdf/runtime/error.h"

namespace reliefdf::detail {
namespace {

static_assert(std::endian::native == std::endian::little, "the KTX 2.0 codec assumes a little-endian host");

// The Khronos Data Format Specification's values for a one-channel RGBSDA texel (khr_df.h names).
constexpr std::uint32_t kDfdVersion = 2;           // KHR_DF_VERSIONNUMBER_1_3
constexpr std::uint8_t kModelRgbsda = 1;           // KHR_DF_MODEL_RGBSDA
constexpr std::uint8_t kPrimariesBt709 = 1;        // KHR_DF_PRIMARIES_BT709
constexpr std::uint8_t kTransferLinear = 1;        // KHR_DF_TRANSFER_LINEAR
constexpr std::uint8_t kChannelRed = 0;            // KHR_DF_CHANNEL_RGBSDA_RED
constexpr std::uint8_t kQualifierSigned = 1 << 6;  // KHR_DF_SAMPLE_DATATYPE_SIGNED
constexpr std::uint8_t kQualifierFloat = 1 << 7;   // KHR_DF_SAMPLE_DATATYPE_FLOAT

constexpr std::size_t kHeaderBytes = 80;        // identifier, 9 UInt32s, the index
constexpr std::size_t kLevelIndexBytes = 24;    // one level: byteOffset, byteLength, uncompressedByteLength
constexpr std::size_t kDfdBytes = 4 + 24 + 16;  // dfdTotalSize, the block's 6 words, one sample of 4

constexpr std::array<Ktx2TexelFormat, 3> kFormats{{
    {8, 9, "R8_UNORM"},
    {16, 76, "R16_SFLOAT"},
    {32, 100, "R32_SFLOAT"},
}};

void put_u32(std::string& out, std::uint32_t value) {
    for (int b = 0; b < 4; ++b) out.push_back(char((value >> (8 * b)) & 0xff));
}
void put_u64(std::string& out, std::uint64_t value) {
    for (int b = 0; b < 8; ++b) out.push_back(char((value >> (8 * b)) & 0xff));
}
std::uint32_t get_u32(std::string_view bytes, std::size_t at) {
    std::uint32_t value = 0;
    std::memcpy(&value, bytes.data() + at, sizeof value);
    return value;
}
std::uint64_t get_u64(std::string_view bytes, std::size_t at) {
    std::uint64_t value = 0;
    std::memcpy(&value, bytes.data() + at, sizeof value);
    return value;
}
std::uint64_t round_up_4(std::uint64_t n) { return (n + 3) / 4 * 4; }

/// The Basic Data Format Descriptor of `format` (dfdTotalSize first): one sample, the red channel,
/// linear, BT.709 primaries; sampleLower/Upper 0 and 255 for UNORM, the floats -1 and 1 for SFLOAT
/// (as the Khronos tools write them for every float width).
std::string data_format_descriptor(const Ktx2TexelFormat& format) {
    const bool is_float = format.bits != 8;
    std::string dfd;
    put_u32(dfd, std::uint32_t(kDfdBytes));
    put_u32(dfd, 0);                                                   // vendorId KHRONOS, descriptorType BASICFORMAT
    put_u32(dfd, kDfdVersion | (std::uint32_t(kDfdBytes - 4) << 16));  // versionNumber, descriptorBlockSize
    put_u32(dfd, std::uint32_t(kModelRgbsda) | std::uint32_t(kPrimariesBt709) << 8 | std::uint32_t(kTransferLinear) << 16);
    put_u32(dfd, 0);               // texelBlockDimension0..3: 1 x 1 x 1 x 1
    put_u32(dfd, format.bytes());  // bytesPlane0 = the texel's bytes, bytesPlane1..3 = 0
    put_u32(dfd, 0);               // bytesPlane4..7
    const std::uint8_t channel = kChannelRed | (is_float ? kQualifierFloat | kQualifierSigned : 0);
    put_u32(dfd, std::uint32_t(format.bits - 1) << 16 | std::uint32_t(channel) << 24);  // bitOffset 0, bitLength - 1
    put_u32(dfd, 0);                                                                    // samplePosition0..3
    put_u32(dfd, is_float ? std::bit_cast<std::uint32_t>(-1.0f) : 0u);                  // sampleLower
    put_u32(dfd, is_float ? std::bit_cast<std::uint32_t>(1.0f) : 255u);                 // sampleUpper
    return dfd;
}

[[noreturn]] void unreadable(const std::filesystem::path& path, const std::string& reason) {
    throw Error(quoted(path) + " is not a readable KTX 2.0 file: " + one_line(reason));
}

/// Whether [offset, offset + length) lies within a file of `size` bytes (no overflow).
bool fits(std::uint64_t offset, std::uint64_t length, std::uint64_t size) {
    return offset <= size && length <= size - offset;
}

std::string range(std::uint64_t offset, std::uint64_t length) {
    return "bytes " + std::to_string(offset) + " + " + std::to_string(length);
}

/// The key/value entries of [kvd, kvd + length): each a UInt32 byte length, a NUL-terminated key
/// and its value, padded to 4 bytes; keys unique and sorted by code point (byte order of UTF-8).
std::map<std::string, std::string> parse_key_values(std::string_view kvd, const std::filesystem::path& path) {
    std::map<std::string, std::string> entries;
    std::optional<std::string> previous;
    std::size_t at = 0;
    while (at < kvd.size()) {
        if (kvd.size() - at < 4) unreadable(path, "the key/value data ends inside an entry's length");
        const std::uint32_t length = get_u32(kvd, at);
        at += 4;
        if (length < 2 || length > kvd.size() - at)
            unreadable(path, "a key/value entry of " + std::to_string(length) + " bytes does not fit the " +
                                 std::to_string(kvd.size() - at) + " bytes left of the key/value data");
        const std::string_view entry = kvd.substr(at, length);
        const std::size_t nul = entry.find('\0');
        if (nul == std::string_view::npos || nul == 0) unreadable(path, "a key/value entry has no NUL-terminated key");
        std::string key(entry.substr(0, nul));
        if (previous && !(key > *previous))
            unreadable(path, "key/value entry '" + key + "' " + (key == *previous ? "appears twice" : "is out of order"));
        previous = key;
        entries.emplace(std::move(key), std::string(entry.substr(nul + 1)));
        at += length;
        const std::size_t padding = std::size_t(round_up_4(length) - length);
        if (padding > kvd.size() - at) unreadable(path, "the key/value data ends inside an entry's padding");
        at += padding;
    }
    return entries;
}

}  // namespace

const Ktx2TexelFormat* ktx2_texel_format(int bits) {
    for (const Ktx2TexelFormat& format : kFormats)
        if (format.bits == bits) return &format;
    return nullptr;
}

void write_ktx2_container(std::ostream& out, const Ktx2Texture& texture, std::string_view level) {
    const Ktx2TexelFormat& format = texture.format;
    const std::string dfd = data_format_descriptor(format);
    std::string kvd;
    for (const auto& [key, value] : texture.key_values) {
        const std::uint64_t length = key.size() + 1 + value.size();
        if (length > UINT32_MAX) throw Error("key/value entry '" + key + "' exceeds 4 GiB");
        put_u32(kvd, std::uint32_t(length));
        kvd += key;
        kvd.push_back('\0');
        kvd += value;
        kvd.append(std::size_t(round_up_4(length) - length), '\0');
    }
    const std::uint64_t dfd_offset = kHeaderBytes + kLevelIndexBytes;
    const std::uint64_t kvd_offset = dfd_offset + dfd.size();
    // The level starts at a multiple of lcm(texel size, 4) = 4 (every format here is 1, 2 or 4 bytes);
    // the key/value data ends at one already.
    const std::uint64_t level_offset = kvd_offset + kvd.size();
    if (kvd_offset + kvd.size() > UINT32_MAX) throw Error("the key/value data exceeds 4 GiB");

    std::string head(kKtx2Identifier);
    for (const std::uint32_t field : {format.vk_format, format.bytes(), texture.width, texture.height, texture.depth,
                                      0u /* layerCount */, 1u /* faceCount */, 1u /* levelCount */,
                                      0u /* supercompressionScheme */, std::uint32_t(dfd_offset),
                                      std::uint32_t(dfd.size()), std::uint32_t(kvd.empty() ? 0 : kvd_offset),
                                      std::uint32_t(kvd.size())})
        put_u32(head, field);
    put_u64(head, 0);  // sgdByteOffset
    put_u64(head, 0);  // sgdByteLength
    put_u64(head, level_offset);
    put_u64(head, level.size());  // byteLength
    put_u64(head, level.size());  // uncompressedByteLength
    out.write(head.data(), std::streamsize(head.size()));
    out.write(dfd.data(), std::streamsize(dfd.size()));
    out.write(kvd.data(), std::streamsize(kvd.size()));
    out.write(level.data(), std::streamsize(level.size()));
}

Ktx2View parse_ktx2_container(std::string_view bytes, const std::filesystem::path& path) {
    const std::uint64_t size = bytes.size();
    if (size < kHeaderBytes + kLevelIndexBytes)
        unreadable(path, "it has " + std::to_string(size) + " bytes, fewer than a KTX 2.0 header and level index");
    if (bytes.substr(0, kKtx2Identifier.size()) != kKtx2Identifier) unreadable(path, "no KTX 2.0 identifier");
    std::array<std::uint32_t, 13> field{};
    for (std::size_t i = 0; i < field.size(); ++i) field[i] = get_u32(bytes, 12 + 4 * i);
    const auto [vk_format, type_size, width, height, depth, layers, faces, levels, scheme, dfd_offset, dfd_length,
                kvd_offset, kvd_length] = field;
    const std::uint64_t sgd_offset = get_u64(bytes, 64), sgd_length = get_u64(bytes, 72);

    Ktx2View view;
    const auto found = std::ranges::find(kFormats, vk_format, &Ktx2TexelFormat::vk_format);
    if (found == kFormats.end())
        unreadable(path, "vkFormat " + std::to_string(vk_format) + " is not R8_UNORM (9), R16_SFLOAT (76) or R32_SFLOAT (100)");
    const Ktx2TexelFormat& format = *found;
    view.texture.format = format;
    if (type_size != format.bytes())
        unreadable(path, "typeSize " + std::to_string(type_size) + ", expected " + std::to_string(format.bytes()) +
                             " for " + std::string(format.name));
    if (width == 0 || height == 0 || depth == 0)
        unreadable(path, "pixel size " + std::to_string(width) + " x " + std::to_string(height) + " x " +
                             std::to_string(depth) + " is not a 3D texture");
    if (layers != 0 || faces != 1) unreadable(path, "it is an array or cube map texture, expected one 3D texture");
    if (levels > 1) unreadable(path, "it has " + std::to_string(levels) + " mip levels, expected one");
    if (scheme != 0) unreadable(path, "supercompression scheme " + std::to_string(scheme) + ", expected none (0)");
    if (sgd_offset != 0 || sgd_length != 0) unreadable(path, "it has supercompression global data without a scheme");
    view.texture.width = width;
    view.texture.height = height;
    view.texture.depth = depth;

    // The one level: its bytes are exactly the texels, at a 4-byte boundary past the index.
    const std::uint64_t level_offset = get_u64(bytes, kHeaderBytes), level_length = get_u64(bytes, kHeaderBytes + 8),
                        uncompressed = get_u64(bytes, kHeaderBytes + 16);
    // width * height < 2^64; the product with depth is checked by division.
    const std::uint64_t plane = std::uint64_t(width) * std::uint64_t(height);
    const bool texels_fit = plane <= UINT64_MAX / depth / format.bytes();
    const std::uint64_t texel_bytes = texels_fit ? plane * depth * format.bytes() : 0;
    if (!texels_fit || level_length != texel_bytes || uncompressed != texel_bytes)
        unreadable(path, "the level holds " + std::to_string(level_length) + " bytes (" + std::to_string(uncompressed) +
                             " uncompressed), expected " + std::to_string(width) + " x " + std::to_string(height) + " x " +
                             std::to_string(depth) + " texels of " + std::to_string(format.bytes()) + " bytes");
    if (!fits(level_offset, level_length, size))
        unreadable(path, "the level (" + range(level_offset, level_length) + ") lies beyond its " + std::to_string(size) +
                             " bytes (truncated?)");
    if (level_offset % 4 != 0 || level_offset < kHeaderBytes + kLevelIndexBytes)
        unreadable(path, "the level starts at byte " + std::to_string(level_offset) + ", not a multiple of 4 past the index");

    // The DFD: exactly the descriptor of the format (nothing else is a texel reliefdf reads).
    if (!fits(dfd_offset, dfd_length, size) || dfd_offset < kHeaderBytes + kLevelIndexBytes)
        unreadable(path, "the data format descriptor (" + range(dfd_offset, dfd_length) + ") lies outside the file");
    const std::string expected = data_format_descriptor(format);
    if (bytes.substr(dfd_offset, dfd_length) != expected)
        unreadable(path, "its data format descriptor does not describe " + std::string(format.name) +
                             " (one linear red sample; Khronos Data Format 1.3)");

    // The key/value data, between the DFD and the level (dfdTotalSize = kvdByteOffset - dfdByteOffset).
    if (kvd_length == 0) {
        if (kvd_offset != 0) unreadable(path, "kvdByteOffset is " + std::to_string(kvd_offset) + " for no key/value data");
    } else {
        if (!fits(kvd_offset, kvd_length, size) || kvd_offset != std::uint64_t(dfd_offset) + dfd_length)
            unreadable(path, "the key/value data (" + range(kvd_offset, kvd_length) +
                                 ") does not follow the data format descriptor inside the file");
        if (std::uint64_t(kvd_offset) + kvd_length > level_offset)
            unreadable(path, "the key/value data overlaps the level");
        view.texture.key_values = parse_key_values(bytes.substr(kvd_offset, kvd_length), path);
    }
    if (std::uint64_t(dfd_offset) + dfd_length > level_offset) unreadable(path, "the data format descriptor overlaps the level");
    view.level = bytes.substr(std::size_t(level_offset), std::size_t(level_length));
    return view;
}

}  // namespace reliefdf::detail
