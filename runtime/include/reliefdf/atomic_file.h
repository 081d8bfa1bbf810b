#pragma once
/// @file atomic_file.h
/// @brief Replace a file all at once: readers see either the old contents or the complete new ones.
/// Every file reliefdf writes (volumes, images, reports) goes through this one path. Implemented in
/// reliefdf::volume_io.

#include <filesystem>
#include <fstream>
#include <functional>

namespace reliefdf {

/// Runs `write` on a binary stream to a fresh temporary file next to `target`, then renames it onto
/// `target`. On any failure (missing or non-directory parent, `write` throwing, an I/O error on the
/// stream, a failed rename) the temporary is removed, `target` is left as it was, and
/// reliefdf::Error("cannot write '<target>': <reason>") is thrown.
void write_file_atomically(const std::filesystem::path& target, const std::function<void(std::ofstream&)>& write);

}  // namespace reliefdf
