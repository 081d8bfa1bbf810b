#pragma once
// Which file a path names, so that commands can refuse an output that is one of their inputs or
// another of their outputs, however the paths spell it.
#include <sys/types.h>

#include <filesystem>
#include <utility>
#include <variant>

namespace reliefdf::cli {

/// (device, inode) where the path exists, symlinks followed, so that a symlink, a hard link and
/// `.`/`..` spellings of one file are equal; else its absolute path with the existing directories
/// resolved. std::filesystem::equivalent compares identities too, but pairwise, and a manifest holds
/// thousands of bakes: these go into maps.
using FileIdentity = std::variant<std::pair<dev_t, ino_t>, std::filesystem::path>;

FileIdentity file_identity(const std::filesystem::path& path);

}  // namespace reliefdf::cli
