// The pre-check of PNG chunk lengths (png_file_check.h).
#include "png_file_check.h"

#include <array>
#include <cstdint>
#include <fstream>

namespace reliefdf {
namespace {

constexpr std::array<unsigned char, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr std::uint32_t kMaxChunkLength = 0x7fffffffu;  // PNG specification, section 5.3

std::uint32_t big_endian_u32(const unsigned char* bytes) {
    return std::uint32_t(bytes[0]) << 24 | std::uint32_t(bytes[1]) << 16 | std::uint32_t(bytes[2]) << 8 | bytes[3];
}

bool is_chunk_type(const unsigned char* type) {
    for (int i = 0; i < 4; ++i) {
        const unsigned char c = type[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'))) return false;
    }
    return true;
}

}  // namespace

bool has_png_signature(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::array<unsigned char, 8> head{};
    return in.read(reinterpret_cast<char*>(head.data()), head.size()) && head == kSignature;
}

std::optional<std::string> png_file_problem(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::error_code ec;
    const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
    if (!in || ec) return "cannot be read";
    std::uintmax_t offset = kSignature.size();
    in.seekg(std::streamoff(offset));
    // Chunk: 4-byte length, 4-byte type, data, 4-byte CRC (section 5.3).
    std::array<unsigned char, 8> header{};
    while (offset + header.size() <= file_bytes && in.read(reinterpret_cast<char*>(header.data()), header.size())) {
        const std::uint32_t length = big_endian_u32(header.data());
        const std::string type(reinterpret_cast<const char*>(header.data()) + 4, 4);
        if (!is_chunk_type(header.data() + 4))
            return "a chunk at byte " + std::to_string(offset) + " has no valid type";
        const std::uintmax_t left = file_bytes - offset - header.size();
        if (length > kMaxChunkLength || std::uintmax_t(length) + 4 > left)
            return "chunk '" + type + "' at byte " + std::to_string(offset) + " declares " + std::to_string(length) +
                   " bytes, more than the " + std::to_string(left) + " left in the file";
        if (type == "IEND") return std::nullopt;
        offset += header.size() + std::uintmax_t(length) + 4;
        in.seekg(std::streamoff(offset));
    }
    return std::nullopt;
}

}  // namespace reliefdf
