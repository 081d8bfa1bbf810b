#include "bake_job.h"

#include <map>
#include <string>

#include "commands.h"
#include "file_identity.h"
#include "reliefdf/runtime/error.h"

namespace reliefdf::cli {

void check_bake_jobs(const std::vector<BakeJob>& jobs, const std::function<std::string(std::size_t)>& name) {
    std::map<FileIdentity, std::size_t> inputs, outputs;
    for (std::size_t i = 0; i < jobs.size(); ++i) inputs.emplace(file_identity(jobs[i].input), i);
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        const FileIdentity output = file_identity(jobs[i].output);
        if (const auto it = inputs.find(output); it != inputs.end()) {
            if (it->second == i || file_identity(jobs[i].input) == output)
                throw UsageError(name(i) + " would overwrite its own input with its output " + quoted(jobs[i].output));
            throw UsageError(name(i) + " would overwrite the input of " + name(it->second) + " with its output " +
                             quoted(jobs[i].output));
        }
        const auto [it, added] = outputs.emplace(output, i);
        if (!added) throw UsageError(name(it->second) + " and " + name(i) + " both write " + quoted(jobs[i].output));
    }
}

}  // namespace reliefdf::cli
