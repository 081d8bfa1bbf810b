#pragma once
// The checks every output path gets before any work starts, so that a run never fails at its end
// for a path that could not have been written.
#include <filesystem>

namespace reliefdf::cli {

/// Throws reliefdf::Error with one line when `out` is a directory, a symbolic link to nothing, or in
/// a directory that does not exist. (Each command checks the extension itself.)
void check_output_location(const std::filesystem::path& out);

}  // namespace reliefdf::cli
