#pragma once
// (internal) SHA-256 digests as lowercase hex, by OpenSSL: what a baked file records of its input and
// options (bake_file.h).
#include <filesystem>
#include <string>
#include <string_view>

namespace reliefdf::detail {

/// The SHA-256 of `bytes`, 64 lowercase hex digits.
std::string sha256_hex(std::string_view bytes);
/// The SHA-256 of the file at `path`, read in chunks. Throws reliefdf::Error naming the file when it
/// cannot be opened or read.
std::string sha256_hex_of_file(const std::filesystem::path& path);

}  // namespace reliefdf::detail
