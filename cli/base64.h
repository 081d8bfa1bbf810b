#pragma once
// Base64 (RFC 4648, with padding): how the `view` page carries its binary textures inside HTML.
#include <cstdint>
#include <span>
#include <string>

namespace reliefdf::cli {

/// The characters base64_encode makes of `bytes` bytes: 4 per started group of 3.
constexpr std::uint64_t base64_size(std::uint64_t bytes) { return (bytes + 2) / 3 * 4; }

/// `bytes` in base64, padded with '=' to a multiple of 4 characters.
std::string base64_encode(std::span<const unsigned char> bytes);

}  // namespace reliefdf::cli
