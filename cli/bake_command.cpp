// `reliefdf bake`: height map -> distance volume file (the library's bake_file, with a progress bar).
#include <tbb/global_control.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>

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
    std::string input;
    std::string output;
    int threads = 0;
    bool quiet = false;
    BakeFlags flags;
};

/// bake_file, with its option problems as usage errors: every option comes from a flag, so what the
/// library still refuses is a combination of flags.
FileBakeResult bake_one(const fs::path& input, const fs::path& output, const FileBakeOptions& options) {
    try {
        return bake_file(input, output, options);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
}

int run_bake(const BakeArgs& args) {
    FileBakeOptions options = file_options(args.flags);
    std::optional<tbb::global_control> thread_limit;
    if (args.threads > 0) thread_limit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(args.threads));
    FileBakeResult result;
    {
        ProgressBar bar(!args.quiet);  // outlives the options whose callback draws it
        if (!args.quiet)
            options.bake.progress = [&bar](BakeStage stage, int done, int total) {
                bar.update("baking " + std::string(to_string(stage)), done, total);
            };
        result = bake_one(args.input, args.output, options);
    }
    if (!args.quiet) {
        const VolumeShape& shape = result.shape;
        if (result.up_to_date)
            std::cerr << "up to date: " << args.output << "\n";
        else
            std::cerr << "wrote " << args.output << ": " << shape.width << "x" << shape.height << "x" << shape.slices
                      << " voxels, depth " << shape.depth_texels << " texels, variant " << to_string(options.bake.variant)
                      << " (" << result.seconds << " s)\n";
    }
    return 0;
}

}  // namespace

std::function<int()> add_bake_command(CLI::App& app) {
    auto args = std::make_shared<BakeArgs>();
    CLI::App* cmd = app.add_subcommand("bake", "Bake a height map into a distance volume (.vdb or .exr)");
    cmd->set_version_flag("--version", "reliefdf " RELIEFDF_VERSION);
    cmd->add_option("input", args->input, "Height map (any format OpenImageIO reads)")->required();
    cmd->add_option("-o,--output", args->output, "Output volume: .vdb (OpenVDB grids) or .exr (flipbook atlas)")
        ->required();
    add_bake_flags(cmd, args->flags);
    add_number(cmd, "--threads", args->threads, 0, 1024, "Worker threads, 0 = all cores")->capture_default_str();
    cmd->add_flag("-q,--quiet", args->quiet, "No progress bar or summary");
    return [args] { return run_bake(*args); };
}

}  // namespace reliefdf::cli
