#pragma once
// One file to bake, and the check every list of them passes before anything is baked: no two write
// one file, and no output is any bake's input.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "reliefdf/bake/bake_file.h"

namespace reliefdf::cli {

/// One file to bake.
struct BakeJob {
    std::filesystem::path input, output;
    FileBakeOptions options;
};

/// Throws UsageError (exit 2) when two jobs write the same file, or when a job's output is its own
/// input or another job's input, naming the jobs by `name(index)`. Files are compared by identity:
/// device and inode where the file exists, with symlinks followed, so that a symlink, a hard link and
/// `.`/`..` spellings of one file are that file; where it does not exist yet, by its absolute path
/// with the existing directories resolved. Atomic writes would otherwise replace a height map with
/// the volume baked from it, or let one bake read a file that another is replacing.
void check_bake_jobs(const std::vector<BakeJob>& jobs, const std::function<std::string(std::size_t)>& name);

}  // namespace reliefdf::cli
