#pragma once
/// @file png_file_check.h
/// @brief Checks a PNG file's chunk lengths against its size before libpng reads it.
///
/// libpng 1.6 as Debian 12 builds it (no PNG_SAFE_LIMITS) allocates each ancillary chunk's declared
/// length, up to 2^31 - 1 bytes, before it reads the chunk, and OpenImageIO 2.4 sets no
/// png_set_chunk_malloc_max. A fuzzed 400-byte PNG whose tEXt chunk claims 1.86 GB made the bake
/// allocate that much before it failed (tests/fuzz/corpus/height_map/). The walk bounds every chunk
/// by the bytes that follow it, so nothing libpng allocates for a chunk exceeds the file's size.
/// @note Hand-written: neither OpenImageIO nor libpng offers this check without a custom reader.

#include <filesystem>
#include <optional>
#include <string>

namespace reliefdf {

/// Whether the file at `path` begins with the 8-byte PNG signature.
bool has_png_signature(const std::filesystem::path& path);

/// Why the PNG file at `path` cannot be what its chunks claim, or nullopt: a chunk's length exceeds
/// 2^31 - 1 (PNG specification, section 5.3) or the bytes left in the file, or a chunk type is not
/// four ASCII letters. A file that ends early without such a claim is left to libpng, which reports it.
/// One line, without the path.
std::optional<std::string> png_file_problem(const std::filesystem::path& path);

}  // namespace reliefdf
