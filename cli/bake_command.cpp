// `reliefdf bake`: height map -> distance volume file.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.h"
#include "progress_bar.h"
#include "reliefdf/bake/donnelly_distance.h"
#include "reliefdf/bake/exact_distance.h"
#include "reliefdf/height_field.h"
#include "reliefdf/bake/height_map_loader.h"
#include "reliefdf/bake/refined_distance.h"
#include "reliefdf/volume_io.h"

namespace reliefdf::cli {
namespace {

namespace fs = std::filesystem;

struct BakeArgs {
    std::string input;
    std::string output;
    std::string variant = "donnelly";
    int slices = 16;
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
    int lateral_subdivision = DonnellyOptions{}.lateral_subdivision;
    double interpolate_slices = DonnellyOptions{}.interpolate_slices_up_to;
    double max_angle = 80;
    int directions = RefinedOptions{}.directions;
    int cones = 0;
    int cone_sectors = 4;
};

std::optional<std::pair<int, int>> parse_size(const std::string& text) {
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X')) return std::nullopt;
    if (w < 1 || h < 1 || w > 65536 || h > 65536) return std::nullopt;
    return std::pair{w, h};
}

/// Fails before any work when the output could not be written at the end.
void check_output_path(const fs::path& out) {
    std::error_code ec;
    // Before the extension: `-o some/dir` would otherwise be reported as an unknown extension ''.
    if (fs::is_directory(out, ec)) throw Error("cannot write '" + out.string() + "': is a directory");
    if (!volume_format_from_path(out))
        throw UsageError("unknown output extension '" + out.extension().string() + "' for '" + out.string() +
                         "' (use .vdb or .exr)");
    const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
    if (!fs::is_directory(dir, ec))
        throw Error("cannot write '" + out.string() + "': " +
                    (fs::exists(dir, ec) ? "'" + dir.string() + "' is not a directory"
                                         : "directory '" + dir.string() + "' does not exist"));
}

int run_bake(const BakeArgs& args) {
    const auto start = std::chrono::steady_clock::now();
    const fs::path output(args.output);
    check_output_path(output);

    std::optional<tbb::global_control> thread_limit;
    if (args.threads > 0) thread_limit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(args.threads));

    const HeightMapInfo info = probe_height_map(args.input);
    // The loader allocates the whole source image before any --resize, so it is guarded too.
    const std::uint64_t source_pixels = std::uint64_t(info.width) * std::uint64_t(info.height);
    if (source_pixels > args.max_voxels)
        throw Error("image '" + args.input + "' is " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                    " = " + std::to_string(source_pixels) + " pixels, more than --max-voxels " +
                    std::to_string(args.max_voxels));
    const auto resize = args.resize.empty() ? std::nullopt : parse_size(args.resize);
    const int width = resize ? resize->first : info.width, height = resize ? resize->second : info.height;
    const std::uint64_t voxels = std::uint64_t(width) * std::uint64_t(height) * std::uint64_t(args.slices);
    if (voxels > args.max_voxels)
        throw Error("volume " + std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(args.slices) +
                    " has " + std::to_string(voxels) + " voxels, more than --max-voxels " +
                    std::to_string(args.max_voxels));

    HeightMapOptions load;
    load.channel = args.channel;
    load.resize = resize;
    load.max_pixels = std::max<std::uint64_t>(args.max_voxels, 1);
    const HeightMap map = load_height_map(args.input, load);

    VolumeShape shape{map.width, map.height, args.slices, args.depth.value_or(std::max(map.width, map.height) / 16.0)};
    const WrapMode wrap = *parse_wrap_mode(args.wrap);
    const HeightField field(map.width, map.height, heights_to_depths(map.heights, shape.depth_texels, args.invert), wrap);

    Volume volume;
    volume.shape = shape;
    volume.wrap = wrap;
    volume.source = fs::path(args.input).filename().string();
    volume.surface_depth = field.depths();  // for exact final hits (ReliefTracer, reliefdf compare)
    volume.bake = {{"invert", std::int64_t(args.invert)},
                   // What the loader read: an explicit channel, Rec. 709 luminance of RGB(A), or channel 0.
                   {"channel", args.channel           ? ParameterValue(std::int64_t(*args.channel))
                               : info.channels >= 3   ? ParameterValue(std::string("luminance"))
                                                      : ParameterValue(std::int64_t(0))},
                   {"source_width", std::int64_t(info.width)},
                   {"source_height", std::int64_t(info.height)},
                   {"reliefdf_version", std::string(RELIEFDF_VERSION)}};

    const bool want_donnelly = args.variant != "refined", want_refined = args.variant != "donnelly";

    // The refined map is bounded from a Donnelly map, so it is baked in every case.
    Grid donnelly;
    donnelly.name = "donnelly";
    {
        ProgressBar bar("baking donnelly", !args.quiet);
        if (args.exact) {
            donnelly.values = bake_donnelly_exact(field, shape, [&bar](int done, int total) { bar.update(done, total); });
            donnelly.parameters = {{"method", std::string("exact_cgal_aabb")}};
        } else {
            DonnellyOptions options;
            options.lateral_subdivision = args.lateral_subdivision;
            options.interpolate_slices_up_to = args.interpolate_slices;
            options.progress = [&bar](int done, int total) { bar.update(done, total); };
            donnelly.values = bake_donnelly(field, shape, options);
            donnelly.parameters = {{"method", std::string("lower_envelope_bound")},
                                   {"exact_band_texels", 2.0},
                                   {"lateral_subdivision", std::int64_t(args.lateral_subdivision)},
                                   {"slices_interpolated", std::int64_t(shape.slice_thickness() <= args.interpolate_slices && shape.slices >= 3 ? 1 : 0)}};
        }
    }

    if (want_refined) {
        RefinedOptions options;
        options.binning.max_angle = radians(args.max_angle);
        if (args.cones > 0) {
            options.binning.sectors = args.cone_sectors;
            options.binning.bands = args.cones / args.cone_sectors;
        }
        options.directions = args.directions;
        RefinedMaps maps;
        {
            ProgressBar bar("baking refined", !args.quiet);
            options.progress = [&bar](int done, int total) { bar.update(done, total); };
            maps = bake_refined(field, shape, donnelly.values, options);
        }
        const Parameters common = {
            {"method", std::string("cone_sweep_bound")},
            {"lookup", std::string("trilinear")},
            {"max_angle_deg", args.max_angle},
            {"directions", std::int64_t(args.directions)},
            {"sweep_directions", std::int64_t(maps.sweep_directions)},
            {"max_half_angle_deg", degrees(maps.max_half_angle)},
            {"support_radius_m", maps.support_radius_m},
            {"cone_bands", std::int64_t(options.binning.bands)},
            {"cone_sectors", std::int64_t(options.binning.sectors)},
            {"donnelly_method", donnelly.parameters.at("method")},
        };
        Grid refined{"refined", common, std::move(maps.refined)};
        std::vector<Grid> cones;
        for (std::size_t b = 0; b < maps.cones.size(); ++b) {
            const DirectionPatch bin = options.binning.bin(int(b));
            Parameters p = common;
            p["cone_bin"] = std::int64_t(b);
            p["cone_band"] = std::int64_t(b / options.binning.sectors);
            p["cone_sector"] = std::int64_t(b % options.binning.sectors);
            p["theta_min_deg"] = degrees(bin.theta0);
            p["theta_max_deg"] = degrees(bin.theta1);
            p["phi_min_deg"] = degrees(bin.phi0);
            p["phi_max_deg"] = degrees(bin.phi1);
            cones.push_back({"cone" + std::to_string(b), std::move(p), std::move(maps.cones[b])});
        }
        if (want_donnelly) volume.grids.push_back(std::move(donnelly));
        volume.grids.push_back(std::move(refined));
        for (Grid& g : cones) volume.grids.push_back(std::move(g));
    } else {
        volume.grids.push_back(std::move(donnelly));
    }

    VolumeWriteOptions write;
    write.half = args.half;
    write_volume(volume, output, write);

    if (!args.quiet) {
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::cerr << "wrote " << output.string() << ": " << shape.width << "x" << shape.height << "x" << shape.slices
                  << " voxels, depth " << shape.depth_texels << " texels, variant " << args.variant << " ("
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
    cmd->add_option("--variant", args->variant, "Map variant to bake")
        ->check(CLI::IsMember({"donnelly", "refined", "both"}))
        ->capture_default_str();
    cmd->add_option("--slices", args->slices, "Number of depth slices D")
        ->check(CLI::Range(1, 4096))
        ->capture_default_str();
    cmd->add_option("--depth", args->depth, "Relief depth R in texels (default: max(width, height) / 16)")
        ->check(CLI::Range(1e-6, 1e6))
        ->check(CLI::Validator(  // CLI::Range lets NaN through (every comparison with it is false)
            [](const std::string& s) {
                return std::isnan(std::strtod(s.c_str(), nullptr)) ? "Value " + s + " is not a number" : std::string();
            },
            ""));
    cmd->add_option("--resize", args->resize, "Resample the height map to WxH first")
        ->check(CLI::Validator(
            [](const std::string& s) { return parse_size(s) ? std::string() : "expected WxH with 1 <= W, H <= 65536"; },
            "WxH"));
    cmd->add_option("--channel", args->channel, "Image channel to read (default: luminance of RGB, else channel 0)")
        ->check(CLI::Range(0, 1023));
    cmd->add_flag("--invert", args->invert, "The image stores depth (1 = deepest) instead of height");
    cmd->add_option("--wrap", args->wrap, "Tiling at the borders")
        ->check(CLI::IsMember({"repeat", "clamp"}))
        ->capture_default_str();
    cmd->add_flag("--exact", args->exact, "Exact distances with a CGAL AABB tree (slow; for verification)");
    cmd->add_option("--threads", args->threads, "Worker threads, 0 = all cores")
        ->check(CLI::Range(0, 1024))
        ->capture_default_str();
    cmd->add_flag("--half", args->half, "Store 16-bit floats");
    cmd->add_flag("-q,--quiet", args->quiet, "No progress bar or summary");
    cmd->add_option("--max-voxels", args->max_voxels, "Refuse volumes (and source images) larger than this")
        ->check(CLI::Range(std::uint64_t(1), std::uint64_t(kMaxReadableVoxels)))
        ->capture_default_str();
    cmd->add_option("--lateral-subdivision", args->lateral_subdivision,
                    "Bound sites per texel of the fast bake: larger is tighter (off by ~1/s texel beyond the exact "
                    "2-texel band) and slower")
        ->check(CLI::Range(1, 8))
        ->capture_default_str();
    cmd->add_option("--interpolate-slices", args->interpolate_slices,
                    "Fast bake: when slices are at most this thick (texels), bound every other slice from its two "
                    "neighbours (1.2-1.8x faster, slightly looser); 0 = bake every slice")
        ->check(CLI::Range(0.0, 1e6))
        ->capture_default_str();
    cmd->add_option("--max-angle", args->max_angle,
                    "Refined map: largest angle (degrees) between a view ray and the downward normal")
        ->check(CLI::Range(1.0, 89.0))
        ->capture_default_str();
    cmd->add_option("--directions", args->directions,
                    "Refined map: sweep directions over the cone, at least (bake time is linear in it)")
        ->check(CLI::Range(1, 65536))
        ->capture_default_str();
    cmd->add_option("--cones", args->cones,
                    "Directional cone maps: K = bands x --cone-sectors bins (equal polar bands, equal azimuth "
                    "sectors), one extra grid each; 0 = none")
        ->check(CLI::Range(0, 1024))
        ->capture_default_str();
    cmd->add_option("--cone-sectors", args->cone_sectors, "Azimuth sectors of the cone bins; must divide --cones")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    return [args] {
        if (args->cones > 0 && args->variant == "donnelly") throw UsageError("--cones needs --variant refined or both");
        if (args->cones % args->cone_sectors != 0)
            throw UsageError("--cones " + std::to_string(args->cones) + " is not a multiple of --cone-sectors " +
                             std::to_string(args->cone_sectors));
        return run_bake(*args);
    };
}

}  // namespace reliefdf::cli
