#include "bake_job.h"

#include <sys/stat.h>

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <variant>

#include "commands.h"
#include "reliefdf/runtime/error.h"

namespace reliefdf::cli {
namespace {

namespace fs = std::filesystem;

/// What names one file: (device, inode) where `path` exists, else its resolved absolute path.
/// std::filesystem::equivalent compares identities too, but pairwise, and a manifest holds
/// thousands of bakes: these keys go into a map instead.
using FileIdentity = std::variant<std::pair<dev_t, ino_t>, fs::path>;

FileIdentity identity(const fs::path& path) {
    struct stat info {};
    if (::stat(path.c_str(), &info) == 0) return std::pair{info.st_dev, info.st_ino};
    std::error_code ec;
    fs::path resolved = fs::weakly_canonical(fs::absolute(path, ec), ec);
    if (ec) resolved = fs::absolute(path, ec).lexically_normal();
    return resolved;
}

}  // namespace

void check_bake_jobs(const std::vector<BakeJob>& jobs, const std::function<std::string(std::size_t)>& name) {
    std::map<FileIdentity, std::size_t> inputs, outputs;
    for (std::size_t i = 0; i < jobs.size(); ++i) inputs.emplace(identity(jobs[i].input), i);
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        const FileIdentity output = identity(jobs[i].output);
        if (const auto it = inputs.find(output); it != inputs.end()) {
            if (it->second == i || identity(jobs[i].input) == output)
                throw UsageError(name(i) + " would overwrite its own input with its output " + quoted(jobs[i].output));
            throw UsageError(name(i) + " would overwrite the input of " + name(it->second) + " with its output " +
                             quoted(jobs[i].output));
        }
        const auto [it, added] = outputs.emplace(output, i);
        if (!added) throw UsageError(name(it->second) + " and " + name(i) + " both write " + quoted(jobs[i].output));
    }
}

}  // namespace reliefdf::cli
