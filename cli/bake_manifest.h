#pragma once
// `reliefdf bake --manifest FILE.json`: a build system's list of bakes, each an input, an output and
// the bake flags by their names (docs/cli.md "Batch and manifest" has the schema). The whole manifest is
// checked before anything is baked.
#include <filesystem>
#include <vector>

#include "bake_job.h"
#include "bake_options.h"

namespace reliefdf::cli {

/// The bakes of the manifest at `path`, in its order. Relative paths are taken from the manifest's
/// directory; each entry's flags apply over `defaults` (the command line's). Throws reliefdf::Error
/// when the file cannot be read, and UsageError, naming the entry, for a malformed manifest: not
/// JSON, an unknown key, a value of the wrong type or out of its flag's range, a missing input or
/// output, an output extension no writer knows, or entries whose files collide (check_bake_jobs).
std::vector<BakeJob> read_bake_manifest(const std::filesystem::path& path, const BakeFlags& defaults);

}  // namespace reliefdf::cli
