#include "output_path.h"

#include <string>
#include <system_error>

#include "reliefdf/error.h"

namespace reliefdf::cli {

void check_output_location(const std::filesystem::path& out) {
    namespace fs = std::filesystem;
    std::error_code ec;
    // Before the extension: `-o some/dir` would otherwise be reported as an unknown extension ''.
    if (fs::is_directory(out, ec)) throw Error("cannot write '" + out.string() + "': is a directory");
    // Links are written through (write_file_atomically); one to nothing would fail only after the work.
    if (fs::is_symlink(fs::symlink_status(out, ec)) && !fs::exists(out, ec))
        throw Error("cannot write '" + out.string() + "': it is a symbolic link to a file that does not exist");
    const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
    if (!fs::is_directory(dir, ec))
        throw Error("cannot write '" + out.string() + "': " +
                    (fs::exists(dir, ec) ? "'" + dir.string() + "' is not a directory"
                                         : "directory '" + dir.string() + "' does not exist"));
}

}  // namespace reliefdf::cli
