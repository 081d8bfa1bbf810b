// `reliefdf bake`: height map -> distance volume file.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.h"
#include "number_flag.h"
#include "output_path.h"
#include "progress_bar.h"
#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/height_field.h"
#include "reliefdf/bake/height_map_loader.h"
#include "reliefdf/volume_io.h"

namespace reliefdf::cli {
namespace {

namespace fs = std::filesystem;

/// The command line: what only the CLI decides (files, threads, limits), and the bake's own options.
/// This machine's physical memory in MiB (the default of --max-memory), or 2^40 if unknown.
std::uint64_t physical_memory_mib() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page_bytes = ::sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || page_bytes <= 0) return std::uint64_t(1) << 40;
    return std::uint64_t(pages) * std::uint64_t(page_bytes) >> 20;
}

struct BakeArgs {
    std::string input;
    std::string output;
    std::optional<double> depth;
    std::string resize;
    std::optional<int> channel;
    bool invert = false;
    std::string wrap = "repeat";
    bool exact = false;
    int threads = 0;
    bool half = false;
    bool quiet = false;
    std::uint64_t max_voxels = std::uint64_t(1) << 30;
    std::uint64_t max_memory_mib = physical_memory_mib();
    std::optional<int> horizon_sectors;
    std::optional<double> horizon_min_elevation_deg;
    BakeOptions bake;  ///< variant, slices, the Donnelly and refined knobs, cone bins
};

/// Fails before any work when the output could not be written at the end.
void check_output_path(const fs::path& out) {
    check_output_location(out);
    if (!volume_format_from_path(out))
        throw UsageError("unknown output extension '" + out.extension().string() + "' for '" + out.string() +
                         "' (use .vdb or .exr)");
}

/// The image's pixels and the volume's voxels, each against --max-voxels, and the bake's estimated
/// peak memory against --max-memory, before anything is allocated (the loader allocates the whole
/// source image before any --resize).
void check_sizes(const BakeArgs& args, const HeightMapInfo& info, int width, int height) {
    const std::uint64_t source_pixels = std::uint64_t(info.width) * std::uint64_t(info.height);
    if (source_pixels > args.max_voxels)
        throw Error("image '" + args.input + "' is " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                    " = " + std::to_string(source_pixels) + " pixels, more than --max-voxels " +
                    std::to_string(args.max_voxels));
    // Every grid the file will hold counts: cone maps are a grid each, the horizon map's azimuths a slice each.
    const int count = grid_count(args.bake);
    const std::uint64_t plane = std::uint64_t(width) * std::uint64_t(height);
    const std::uint64_t horizon_values = args.bake.horizon ? plane * std::uint64_t(args.bake.horizon->sectors) : 0;
    const std::uint64_t voxels = plane * std::uint64_t(args.bake.slices) * std::uint64_t(count) + horizon_values;
    if (voxels > args.max_voxels)
        throw Error("volume " + std::to_string(width) + "x" + std::to_string(height) + "x" +
                    std::to_string(args.bake.slices) + (count > 1 ? " in " + std::to_string(count) + " grids" : "") +
                    (args.bake.horizon ? " with a " + std::to_string(args.bake.horizon->sectors) + "-sector horizon map" : "") +
                    " has " + std::to_string(voxels) + " voxels, more than --max-voxels " + std::to_string(args.max_voxels));
    // The decoded image (float samples, and a resized copy) and the bake itself.
    const std::uint64_t image_bytes = source_pixels * std::uint64_t(std::max(info.channels, 1)) * sizeof(float) * 2;
    const std::uint64_t peak_mib = (image_bytes + bake_peak_bytes(width, height, args.bake)) >> 20;
    if (peak_mib > args.max_memory_mib)
        throw Error("baking " + std::to_string(width) + "x" + std::to_string(height) + "x" +
                    std::to_string(args.bake.slices) + " (" + to_string(BakeVariants{args.bake.variant, args.bake.unsafe}) +
                    (args.bake.cone_bins > 0 ? ", " + std::to_string(args.bake.cone_bins) + " cone maps" : "") +
                    ") needs about " + std::to_string(peak_mib) + " MiB, more than --max-memory " +
                    std::to_string(args.max_memory_mib) + " MiB");
}

/// The height map as a surface, and the bake metadata that says how it was read.
struct LoadedSurface {
    HeightField field;
    double depth_texels;
    Parameters source;
};

LoadedSurface load_surface(const BakeArgs& args) {
    const HeightMapInfo info = probe_height_map(args.input);
    HeightMapOptions load;
    load.channel = args.channel;
    load.resize = args.resize.empty() ? std::nullopt : parse_size(args.resize);
    check_sizes(args, info, load.resize ? load.resize->first : info.width, load.resize ? load.resize->second : info.height);
    load.max_pixels = std::max<std::uint64_t>(args.max_voxels, 1);
    const HeightMap map = load_height_map(args.input, load);
    const double depth = args.depth.value_or(std::max(map.width, map.height) / 16.0);
    return {HeightField(map.width, map.height, heights_to_depths(map.heights, depth, args.invert), *parse_wrap_mode(args.wrap)),
            depth, source_parameters(info, load, args.invert)};
}

int run_bake(const BakeArgs& args) {
    const auto start = std::chrono::steady_clock::now();
    const fs::path output(args.output);
    check_output_path(output);
    std::optional<tbb::global_control> thread_limit;
    if (args.threads > 0) thread_limit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(args.threads));

    const LoadedSurface surface = load_surface(args);
    Volume volume;
    {
        ProgressBar bar(!args.quiet);  // outlives the options whose callback draws it
        BakeOptions options = args.bake;
        options.depth_texels = surface.depth_texels;
        options.donnelly_method = args.exact ? DonnellyMethod::ExactCgal : DonnellyMethod::LowerEnvelope;
        options.source = fs::path(args.input).filename().string();
        options.source_parameters = surface.source;
        if (!args.quiet)
            options.progress = [&bar](BakeStage stage, int done, int total) {
                bar.update("baking " + std::string(to_string(stage)), done, total);
            };
        try {
            volume = bake_volume(surface.field, options);
        } catch (const std::invalid_argument& e) {
            // Every option comes from a flag, and the flags are checked: what the bake still refuses
            // is a combination of them.
            throw UsageError(e.what());
        }
    }
    write_volume(volume, output, {.half = args.half});

    if (!args.quiet) {
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const VolumeShape& shape = volume.shape;
        std::cerr << "wrote " << output.string() << ": " << shape.width << "x" << shape.height << "x" << shape.slices
                  << " voxels, depth " << shape.depth_texels << " texels, variant " << to_string(BakeVariants{args.bake.variant, args.bake.unsafe}) << " ("
                  << seconds << " s)\n";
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
    cmd->add_option_function<std::string>(
           "--variant",
           [args](const std::string& text) {
               const BakeVariants v = *parse_bake_variants(text);
               args->bake.variant = v.safe;
               args->bake.unsafe = v.unsafe;
           },
           "Map variants to bake, comma-separated: donnelly, refined or both, and the unsafe donnelly_exact and "
           "refined_exact")
        ->check(CLI::Validator(
            [](const std::string& text) {
                return parse_bake_variants(text) ? std::string()
                                                 : "expected donnelly, refined or both, and/or donnelly_exact, refined_exact, "
                                                   "comma-separated, each once";
            },
            "LIST"))
        ->default_str(std::string(to_string(args->bake.variant)));
    add_number(cmd, "--slices", args->bake.slices, 1, 4096, "Number of depth slices D")->capture_default_str();
    add_number(cmd, "--depth", args->depth, 1e-6, kMaxDepthTexels, "Relief depth R in texels (default: max(width, height) / 16)");
    cmd->add_option("--resize", args->resize, "Resample the height map to WxH first")
        ->check(CLI::Validator(
            [](const std::string& s) { return parse_size(s) ? std::string() : "expected WxH with 1 <= W, H <= 65536"; },
            "WxH"));
    add_number(cmd, "--channel", args->channel, 0, 1023, "Image channel to read (default: luminance of RGB, else channel 0)");
    cmd->add_flag("--invert", args->invert, "The image stores depth (1 = deepest) instead of height");
    cmd->add_option("--wrap", args->wrap, "Tiling at the borders")
        ->check(CLI::IsMember({"repeat", "clamp"}))
        ->capture_default_str();
    cmd->add_flag("--exact", args->exact, "Exact distances with a CGAL AABB tree (slow; for verification)");
    add_number(cmd, "--threads", args->threads, 0, 1024, "Worker threads, 0 = all cores")->capture_default_str();
    cmd->add_flag("--half", args->half, "Store 16-bit floats");
    cmd->add_flag("-q,--quiet", args->quiet, "No progress bar or summary");
    add_number(cmd, "--max-voxels", args->max_voxels, std::uint64_t(1), std::uint64_t(kMaxReadableVoxels),
               "Refuse volumes (voxels of all grids, cone maps included) and source images (pixels) larger than this")
        ->capture_default_str();
    add_number(cmd, "--max-memory", args->max_memory_mib, std::uint64_t(1), std::uint64_t(1) << 40,
               "Refuse bakes whose estimated peak memory (image, grids and working set) exceeds this many MiB "
               "(default: this machine's physical memory)");
    add_number(cmd, "--lateral-subdivision", args->bake.lateral_subdivision, 1, 8,
               "Bound sites per texel of the fast bake: larger is tighter (off by ~1/s texel beyond the exact "
               "2-texel band) and slower")
        ->capture_default_str();
    add_number(cmd, "--interpolate-slices", args->bake.interpolate_slices_up_to, 0.0, 1e6,
               "Fast bake: when slices are at most this thick (texels), bound every other slice from its two "
               "neighbours (1.2-1.8x faster, slightly looser); 0 = bake every slice")
        ->capture_default_str();
    add_number(cmd, "--max-angle", args->bake.max_angle_deg, 1.0, 89.0,
               "Refined map: largest angle (degrees) between a view ray and the downward normal")
        ->capture_default_str();
    add_number(cmd, "--directions", args->bake.directions, 1, 65536,
               "Refined map: sweep directions over the cone, at least (bake time is linear in it)")
        ->capture_default_str();
    cmd->add_option_function<std::string>(
           "--lookup", [args](const std::string& text) { args->bake.lookup = *parse_lookup(text); },
           "Refined and cone maps: the lookup their values are safe for (nearest: the voxel whose cell holds the "
           "point, tighter and one fetch)")
        ->check(CLI::Validator(
            [](const std::string& text) { return parse_lookup(text) ? std::string() : "expected trilinear or nearest"; },
            "{trilinear,nearest}"))
        ->default_str(std::string(to_string(args->bake.lookup)));
    add_number(cmd, "--cones", args->bake.cone_bins, 0, 1024,
               "Directional cone maps: K = bands x --cone-sectors bins (equal polar bands, equal azimuth "
               "sectors), one extra grid each; 0 = none")
        ->capture_default_str();
    add_number(cmd, "--cone-sectors", args->bake.cone_sectors, 1, 64, "Azimuth sectors of the cone bins; must divide --cones")
        ->capture_default_str();
    cmd->add_option_function<std::string>(
           "--cone-band-spacing", [args](const std::string& text) { args->bake.cone_band_spacing = *parse_band_spacing(text); },
           "How the polar bands of the cone bins divide the cone: equal angles, or grazing (equal ratios of 1/cos theta)")
        ->check(CLI::Validator([](const std::string& text) { return parse_band_spacing(text) ? std::string() : "expected equal or grazing"; },
                               "{equal,grazing}"))
        ->default_str("equal");
    add_number(cmd, "--horizon", args->horizon_sectors, kMinHorizonSectors, kMaxHorizonSectors,
               "Also store a horizon map of S azimuths (render --filter ewa-visibility --visibility horizon reads it)");
    add_number(cmd, "--horizon-min-elevation", args->horizon_min_elevation_deg, 0.1, 89.0,
               "Horizon map: below this elevation (degrees) it only answers 'hidden' (default: " +
                   to_string(ParameterValue(HorizonOptions{}.min_elevation_deg)) + ")");
    return [args] {
        if (args->bake.cone_bins > 0 && args->bake.variant != BakeVariant::Refined && args->bake.variant != BakeVariant::Both)
            throw UsageError("--cones needs --variant refined or both");
        if (args->bake.cone_bins % args->bake.cone_sectors != 0)
            throw UsageError("--cones " + std::to_string(args->bake.cone_bins) + " is not a multiple of --cone-sectors " +
                             std::to_string(args->bake.cone_sectors));
        if (args->horizon_sectors)
            args->bake.horizon = HorizonOptions{
                .sectors = *args->horizon_sectors,
                .min_elevation_deg = args->horizon_min_elevation_deg.value_or(HorizonOptions{}.min_elevation_deg)};
        else if (args->horizon_min_elevation_deg)
            throw UsageError("--horizon-min-elevation needs --horizon");
        return run_bake(*args);
    };
}

}  // namespace reliefdf::cli
