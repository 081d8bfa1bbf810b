#pragma once
// The flags of `reliefdf bake` that set a bake option (every flag but the files, --threads, --quiet
// and --force): registered once, on the command and on each entry of a --manifest, so that both take
// the same names, values, checks and messages.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "reliefdf/bake/bake_file.h"

namespace reliefdf::cli {

/// Where the flags are parsed to; file_options() turns it into the library's options.
struct BakeFlags {
    std::string resize;
    bool exact = false;
    bool unverified = false;  ///< --unverified: ImageReaders::Any
    std::uint64_t max_memory_mib = physical_memory_bytes() >> 20;
    std::optional<int> horizon_sectors;
    std::optional<double> horizon_min_elevation_deg;
    FileBakeOptions file;  ///< depth, channel, invert, wrap, half, max_voxels and the bake options
};

/// The JSON type a manifest gives a flag's value as.
enum class FlagValue { Boolean,
                       Number,
                       Text };

struct BakeFlag {
    std::string name;  ///< without the leading "--", e.g. "max-voxels"
    FlagValue value;
};

/// Registers the bake-option flags on `command`, bound to `flags` (which must outlive it), and
/// returns them in the order of --help.
std::vector<BakeFlag> add_bake_flags(CLI::App* command, BakeFlags& flags);

/// The library's options from parsed flags. Throws UsageError for what a flag's own check cannot see
/// (--horizon-min-elevation without --horizon).
FileBakeOptions file_options(const BakeFlags& flags);

}  // namespace reliefdf::cli
