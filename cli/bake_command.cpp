// `reliefdf bake`: height maps -> distance volume files, one (-o) or many (--output-dir, --manifest),
// through the library's bake_file; a progress bar for one, a line per file and a summary for many.
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bake_manifest.h"
#include "bake_options.h"
#include "commands.h"
#include "number_flag.h"
#include "progress_bar.h"
#include "reliefdf/bake/bake_file.h"

namespace reliefdf::cli {
namespace {

namespace fs = std::filesystem;

/// The command line: what only the CLI decides (files, threads, output), and the bake's own options.
struct BakeArgs {
    std::vector<std::string> inputs;
    std::string output;
    std::string output_dir;
    std::string format;
    std::string manifest;
    int threads = 0;
    bool quiet = false;
    bool force = false;
    BakeFlags flags;
};

/// bake_file, with its option problems as usage errors: every option comes from a flag, so what the
/// library still refuses is a combination of flags.
FileBakeResult bake_one(const BakeJob& job) {
    try {
        return bake_file(job.input, job.output, job.options);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
}

std::string summary(const BakeJob& job, const FileBakeResult& result) {
    if (result.up_to_date) return "up to date: " + printable(job.output.string());
    const VolumeShape& shape = result.shape;
    std::ostringstream text;
    text << "wrote " << printable(job.output.string()) << ": " << shape.width << "x" << shape.height << "x" << shape.slices
         << " voxels, depth " << shape.depth_texels << " texels, variant " << to_string(BakeVariants{job.options.bake.variant, job.options.bake.unsafe}) << " ("
         << result.seconds << " s)";
    return text.str();
}

/// `reliefdf bake IN -o OUT`: failures are thrown (one line, exit 1 or 2).
int run_single(const BakeJob& job, bool quiet) {
    BakeJob drawn = job;
    FileBakeResult result;
    {
        ProgressBar bar(!quiet);  // outlives the options whose callback draws it
        if (!quiet)
            drawn.options.bake.progress = [&bar](BakeStage stage, int done, int total) {
                bar.update("baking " + std::string(to_string(stage)), done, total);
            };
        result = bake_one(drawn);
    }
    if (!quiet) std::cerr << summary(job, result) << "\n";
    return 0;
}

/// Many files at once, in parallel across files (each bake is parallel inside too; TBB shares the
/// threads). A file's failure is reported with the others at the end and does not stop the rest. The
/// lines are printed after the bakes, in input order: the image loader silences stderr while it reads.
int run_batch(const std::vector<BakeJob>& jobs, bool quiet) {
    std::vector<std::optional<FileBakeResult>> results(jobs.size());
    std::vector<std::optional<std::string>> failures(jobs.size());
    tbb::parallel_for(std::size_t(0), jobs.size(), std::size_t(1), [&](std::size_t i) {
        try {
            results[i] = bake_file(jobs[i].input, jobs[i].output, jobs[i].options);
        } catch (const std::bad_alloc&) {
            failures[i] = "out of memory (lower --max-voxels or the volume size)";
        } catch (const std::exception& e) {
            failures[i] = one_line(e.what());
        }
    });
    std::size_t failed = 0, up_to_date = 0;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        failed += failures[i] ? 1 : 0;
        if (!results[i]) continue;
        up_to_date += results[i]->up_to_date ? 1 : 0;
        if (!quiet) std::cerr << summary(jobs[i], *results[i]) << "\n";
    }
    if (failed == 0) {
        if (!quiet)
            std::cerr << "baked " << jobs.size() - up_to_date << " of " << jobs.size() << " files, " << up_to_date
                      << " up to date\n";
        return 0;
    }
    std::cerr << "reliefdf: error: " << failed << " of " << jobs.size() << " bakes failed:\n";
    for (std::size_t i = 0; i < jobs.size(); ++i)
        if (failures[i]) std::cerr << printable(jobs[i].input.string()) << ": " << *failures[i] << "\n";
    return kExitFailure;
}

/// The jobs of the command line's input files, each written to -o or into --output-dir.
std::vector<BakeJob> input_jobs(const BakeArgs& args, const FileBakeOptions& options) {
    if (args.inputs.empty()) throw UsageError("no input: name one or more height maps, or --manifest FILE.json");
    if (!args.output.empty() && !args.output_dir.empty()) throw UsageError("-o and --output-dir exclude each other");
    if (args.output.empty() && args.output_dir.empty())
        throw UsageError("--output is required (or --output-dir DIR for several inputs)");
    if (!args.format.empty() && args.output_dir.empty())
        throw UsageError("--format needs --output-dir (the extension of -o names the format)");
    std::vector<BakeJob> jobs;
    if (!args.output.empty()) {
        if (args.inputs.size() > 1) {
            std::string names;
            for (const std::string& input : args.inputs) names += (names.empty() ? "" : ", ") + input;
            throw UsageError("-o names one output, but " + std::to_string(args.inputs.size()) + " inputs were given (" +
                             names + "); use --output-dir DIR");
        }
        jobs.push_back({args.inputs.front(), args.output, options});
        check_bake_jobs(jobs, [&](std::size_t) { return reliefdf::quoted(args.inputs.front()); });
        return jobs;
    }
    const std::string extension = "." + (args.format.empty() ? std::string("vdb") : args.format);
    for (const std::string& input : args.inputs)
        jobs.push_back({input, fs::path(args.output_dir) / (fs::path(input).stem().string() + extension), options});
    check_bake_jobs(jobs, [&](std::size_t i) { return reliefdf::quoted(args.inputs[i]); });
    std::error_code ec;
    if (!fs::is_directory(args.output_dir, ec))
        throw Error("cannot write into " + reliefdf::quoted(args.output_dir) + ": " +
                    (fs::exists(args.output_dir, ec) ? "not a directory" : "directory does not exist"));
    return jobs;
}

int run_bake(const BakeArgs& args) {
    std::vector<BakeJob> jobs;
    BakeFlags flags = args.flags;
    if (!args.manifest.empty()) {
        if (!args.inputs.empty() || !args.output.empty() || !args.output_dir.empty() || !args.format.empty())
            throw UsageError("--manifest names the inputs and outputs: drop input files, -o, --output-dir and --format");
        jobs = read_bake_manifest(args.manifest, flags);
    } else {
        FileBakeOptions options = file_options(flags);
        try {
            check_file_bake_options(options);
        } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
        }
        jobs = input_jobs(args, options);
    }
    const bool batch = !args.manifest.empty() || !args.output_dir.empty();
    for (BakeJob& job : jobs) {
        job.options.force = args.force;
        // A batch checks every output's format against its flags before any bake (one -o gets the same
        // check from bake_file, after the output's location).
        if (!batch) continue;
        try {
            check_output_format(job.output, job.options);
        } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
        }
    }

    std::optional<tbb::global_control> thread_limit;
    if (args.threads > 0) thread_limit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(args.threads));
    if (!batch) return run_single(jobs.front(), args.quiet);
    return run_batch(jobs, args.quiet);
}

}  // namespace

std::function<int()> add_bake_command(CLI::App& app) {
    auto args = std::make_shared<BakeArgs>();
    CLI::App* cmd = app.add_subcommand("bake", "Bake height maps into distance volumes (.vdb, .exr or .ktx2)");
    cmd->set_version_flag("--version", "reliefdf " RELIEFDF_VERSION);
    cmd->add_option("input", args->inputs, "Height maps (any format OpenImageIO reads)");
    cmd->add_option("-o,--output", args->output, "Output volume of one input: .vdb (OpenVDB grids), .exr (flipbook atlas) or .ktx2 (one 3D texture)");
    cmd->add_option("--output-dir", args->output_dir,
                    "Bake every input into this existing directory, as <input stem>.<--format>, in parallel");
    cmd->add_option("--format", args->format, "Format of --output-dir's files (default: vdb)")
        ->check(CLI::IsMember({"vdb", "exr", "ktx2"}));
    cmd->add_option("--manifest", args->manifest,
                    "Bake the entries of this JSON file (input, output and flags each; docs/cli.md \"Batch and manifest\")");
    add_bake_flags(cmd, args->flags);
    add_number(cmd, "--threads", args->threads, kThreadsRange, "Worker threads, 0 = all cores")->capture_default_str();
    cmd->add_flag("--force", args->force, "Bake outputs that are already up to date too");
    cmd->add_flag("-q,--quiet", args->quiet, "No progress bar or summary");
    return [args] { return run_bake(*args); };
}

}  // namespace reliefdf::cli
