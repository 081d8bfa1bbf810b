#pragma once
/// @file file_bytes.h
/// @brief Reading a file's bytes into memory through a checked stream (the readers' pre-parse checks).

#include <cstddef>
#include <filesystem>
#include <limits>
#include <string>

namespace reliefdf::detail {

/// The first `max_bytes` bytes of the file at `path` (all of them by default). Throws Error naming the
/// file if it cannot be opened or a read fails.
std::string read_file_bytes(const std::filesystem::path& path,
                            std::size_t max_bytes = std::numeric_limits<std::size_t>::max());

}  // namespace reliefdf::detail
