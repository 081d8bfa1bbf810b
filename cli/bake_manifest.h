#pragma once
// `reliefdf bake --manifest FILE.json`: a build system's list of bakes, each an input, an output and
// the bake flags by their names (docs/cli.md "Batch and manifest" has the schema). The whole manifest is
// checked before anything is baked.
#include <filesystem>
#include <vector>

#include "bake_options.h"
#include "reliefdf/bake/bake_file.h"

namespace reliefdf::cli {

/// One file to bake.
struct BakeJob {
    std::filesystem::path input, output;
    FileBakeOptions options;
};

/// The bakes of the manifest at `path`, in its order. Relative paths are taken from the manifest's
/// directory; each entry's flags apply over `defaults` (the command line's). Throws reliefdf::Error
/// when the file cannot be read, and UsageError, naming the entry, for a malformed manifest: not
/// JSON, an unknown key, a value of the wrong type or out of its flag's range, a missing input or
/// output, an output extension no writer knows, or two entries with the same output.
std::vector<BakeJob> read_bake_manifest(const std::filesystem::path& path, const BakeFlags& defaults);

/// Throws UsageError when two jobs write the same file (after resolving `.`, `..` and links), naming
/// both by `name(index)`.
void check_distinct_outputs(const std::vector<BakeJob>& jobs, const std::function<std::string(std::size_t)>& name);

}  // namespace reliefdf::cli
