#pragma once
// The `reliefdf` subcommands. Each registers its options on the parent app and returns the function
// that runs it after a successful parse. Run functions return the process exit code and throw
// reliefdf::Error for failures (exit 1); CLI11 reports usage errors (exit 2).

#include <CLI/CLI.hpp>

#include <functional>

#include "reliefdf/error.h"
#include "reliefdf/volume_io.h"

namespace reliefdf::cli {

inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

/// A bad command line found after parsing (e.g. an output extension no writer knows): exit 2.
class UsageError : public Error {
public:
    using Error::Error;
};

/// --unverified: also read .vdb files without an integrity trailer (VolumeReadOptions).
inline void add_unverified_flag(CLI::App* command, VolumeReadOptions& options) {
    command->add_flag("--unverified", options.allow_unverified_vdb,
                      "Also read a .vdb without reliefdf's integrity trailer (another tool's, or an older reliefdf's); "
                      "OpenVDB then parses unchecked bytes, and a damaged file can crash it");
}

std::function<int()> add_bake_command(CLI::App& app);
std::function<int()> add_info_command(CLI::App& app);
std::function<int()> add_compare_command(CLI::App& app);
std::function<int()> add_render_command(CLI::App& app);

}  // namespace reliefdf::cli
