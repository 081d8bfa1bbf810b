#pragma once
// The `reliefdf` subcommands. Each registers its options on the parent app and returns the function
// that runs it after a successful parse. Run functions return the process exit code and throw
// reliefdf::Error for failures (exit 1); CLI11 reports usage errors (exit 2).

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

#include "reliefdf/image/image_readers.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/io/volume_io.h"

namespace reliefdf::cli {

inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

/// A bad command line found after parsing (e.g. an output extension no writer knows): exit 2.
class UsageError : public Error {
public:
    using Error::Error;
};

/// The help of bake's --unverified (ImageReaders::Any).
inline const std::string kUnverifiedImageHelp =
    "Let OpenImageIO pick the image reader, among all it has, instead of reading only the formats reliefdf checks (" +
    checked_image_formats() + ") by their content; a damaged or hostile file can then crash a reader";

/// --unverified: also read .vdb files without an integrity trailer (VolumeReadOptions); with `readers`,
/// also images in any format OpenImageIO reads (ImageReaders::Any).
inline void add_unverified_flag(CLI::App* command, VolumeReadOptions& options, ImageReaders* readers = nullptr) {
    const std::string help =
        "Also read a .vdb without reliefdf's integrity trailer (another tool's, or an older reliefdf's)" +
        std::string(readers ? ", and images in any format OpenImageIO reads, not only " + checked_image_formats() : "") +
        "; unchecked bytes then reach OpenVDB's (and OpenImageIO's) parsers, and a damaged file can crash them";
    command->add_flag_callback(
        "--unverified", [&options, readers] {
            options.allow_unverified_vdb = true;
            if (readers) *readers = ImageReaders::Any;
        },
        help);
}

std::function<int()> add_bake_command(CLI::App& app);
std::function<int()> add_info_command(CLI::App& app);
std::function<int()> add_compare_command(CLI::App& app);
std::function<int()> add_render_command(CLI::App& app);
std::function<int()> add_view_command(CLI::App& app);

}  // namespace reliefdf::cli
