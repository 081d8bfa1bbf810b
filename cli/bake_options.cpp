#include "bake_options.h"

#include "commands.h"
#include "number_flag.h"
#include "reliefdf/runtime/horizon_map.h"
#include "reliefdf/io/volume_io.h"

namespace reliefdf::cli {

std::vector<BakeFlag> add_bake_flags(CLI::App* command, BakeFlags& flags) {
    std::vector<BakeFlag> registered;
    const auto record = [&registered](FlagValue value, CLI::Option* option) {
        registered.push_back({option->get_lnames().front(), value});
    };
    record(FlagValue::Text,
           command->add_option_function<std::string>(
                      "--variant",
                      [&flags](const std::string& text) {
                          const BakeVariants v = *parse_bake_variants(text);
                          flags.file.bake.variant = v.safe;
                          flags.file.bake.unsafe = v.unsafe;
                      },
                      "Map variants to bake, comma-separated: donnelly, refined or both, plus donnelly_unsafe and "
                      "refined_unsafe")
               ->check(CLI::Validator(
                   [](const std::string& text) {
                       return parse_bake_variants(text) ? std::string()
                                                        : "expected donnelly, refined or both, and/or donnelly_unsafe, "
                                                          "refined_unsafe, comma-separated, each once";
                   },
                   "LIST"))
               ->default_str(std::string(to_string(flags.file.bake.variant))));
    record(FlagValue::Number,
           add_number(command, "--slices", flags.file.bake.slices, kSlicesRange, "Number of depth slices D")->capture_default_str());
    record(FlagValue::Number,
           add_number(command, "--depth", flags.file.depth, kDepthRange, "Relief depth R in texels (default: max(width, height) / 16)"));
    record(FlagValue::Text,
           command->add_option("--resize", flags.resize, "Resample the height map to WxH first")
               ->check(CLI::Validator(
                   [](const std::string& s) { return parse_size(s) ? std::string() : "expected WxH with 1 <= W, H <= 65536"; },
                   "WxH")));
    record(FlagValue::Number,
           add_number(command, "--channel", flags.file.channel, kChannelRange, "Image channel to read (default: luminance of RGB, else channel 0)"));
    record(FlagValue::Boolean,
           command->add_flag("--invert", flags.file.invert, "The image stores depth (1 = deepest) instead of height"));
    record(FlagValue::Text,
           command->add_option_function<std::string>(
                      "--wrap", [&flags](const std::string& text) { flags.file.wrap = *parse_wrap_mode(text); }, "Tiling at the borders")
               ->check(CLI::IsMember({"repeat", "clamp"}))
               ->default_str(std::string(to_string(flags.file.wrap))));
    record(FlagValue::Boolean,
           command->add_flag("--exact", flags.exact, "Exact distances with a CGAL AABB tree (slow; for verification)"));
    record(FlagValue::Boolean,
           command->add_flag("--half", flags.file.half, "Store 16-bit floats, each rounded down (.vdb and .exr)"));
    record(FlagValue::Number,
           command->add_option("--bits", flags.file.bits,
                               "Bits per stored value of a .ktx2: 8 (R8_UNORM), 16 (R16_SFLOAT) or 32 (R32_SFLOAT), each "
                               "rounded down (default: " +
                                   std::to_string(kDefaultKtx2Bits) + ")")
               ->check(CLI::IsMember({8, 16, 32})));
    record(FlagValue::Boolean, command->add_flag("--unverified", flags.unverified, kUnverifiedImageHelp));
    record(FlagValue::Number,
           add_number(command, "--max-voxels", flags.file.max_voxels, kMaxVoxelsRange,
                      "Refuse volumes (voxels of all grids, cone maps included) and source images (pixels) larger than this")
               ->capture_default_str());
    record(FlagValue::Number,
           add_number(command, "--max-memory", flags.max_memory_mib, kMaxMemoryMibRange,
                      "Refuse bakes whose estimated peak memory (image, grids and working set) exceeds this many MiB "
                      "(default: this machine's physical memory)"));
    record(FlagValue::Number,
           add_number(command, "--lateral-subdivision", flags.file.bake.lateral_subdivision, kLateralSubdivisionRange,
                      "Bound sites per texel of the fast bake: larger is tighter (off by ~1/s texel beyond the exact "
                      "2-texel band) and slower")
               ->capture_default_str());
    record(FlagValue::Number,
           add_number(command, "--interpolate-slices", flags.file.bake.interpolate_slices_up_to, kInterpolateSlicesRange,
                      "Fast bake: when slices are at most this thick (texels), bound every other slice from its two "
                      "neighbours (1.2-1.8x faster, slightly looser); 0 = bake every slice")
               ->capture_default_str());
    record(FlagValue::Number,
           add_number(command, "--max-angle", flags.file.bake.max_angle_deg, kMaxAngleRange,
                      "Refined map: largest angle (degrees) between a view ray and the downward normal")
               ->capture_default_str());
    record(FlagValue::Number,
           add_number(command, "--directions", flags.file.bake.directions, kDirectionsRange,
                      "Refined map: sweep directions over the cone, at least (bake time is linear in it)")
               ->capture_default_str());
    record(FlagValue::Number,
           add_number(command, "--cones", flags.file.bake.cone_bins, kConesRange,
                      "Directional cone maps: K = bands x --cone-sectors bins (equal polar bands, equal azimuth "
                      "sectors), one extra grid each; 0 = none")
               ->capture_default_str());
    record(FlagValue::Number,
           add_number(command, "--cone-sectors", flags.file.bake.cone_sectors, kConeSectorsRange, "Azimuth sectors of the cone bins; must divide --cones")
               ->capture_default_str());
    record(FlagValue::Text,
           command->add_option_function<std::string>(
                      "--cone-band-spacing",
                      [&flags](const std::string& text) { flags.file.bake.cone_band_spacing = *parse_band_spacing(text); },
                      "How the polar bands of the cone bins divide the cone: equal angles, or grazing (equal ratios of "
                      "1/cos theta)")
               ->check(CLI::Validator(
                   [](const std::string& text) { return parse_band_spacing(text) ? std::string() : "expected equal or grazing"; },
                   "{equal,grazing}"))
               ->default_str("equal"));
    record(FlagValue::Text,
           command->add_option_function<std::string>(
                      "--lookup", [&flags](const std::string& text) { flags.file.bake.lookup = *parse_lookup(text); },
                      "Refined and cone maps: the lookup their values are safe for (nearest: the voxel whose cell holds the "
                      "point, tighter and one fetch)")
               ->check(CLI::Validator(
                   [](const std::string& text) { return parse_lookup(text) ? std::string() : "expected trilinear or nearest"; },
                   "{trilinear,nearest}"))
               ->default_str(std::string(to_string(flags.file.bake.lookup))));
    record(FlagValue::Number,
           add_number(command, "--horizon", flags.horizon_sectors, kHorizonSectorsRange,
                      "Also store a horizon map of S azimuths (render --filter ewa-visibility --visibility horizon reads it)"));
    record(FlagValue::Number,
           add_number(command, "--horizon-min-elevation", flags.horizon_min_elevation_deg, kHorizonMinElevationRange,
                      "Horizon map: below this elevation (degrees) it only answers 'hidden' (default: " +
                          to_string(ParameterValue(HorizonOptions{}.min_elevation_deg)) + ")"));
    return registered;
}

FileBakeOptions file_options(const BakeFlags& flags) {
    FileBakeOptions options = flags.file;
    options.resize = flags.resize.empty() ? std::nullopt : parse_size(flags.resize);
    options.max_memory_bytes = flags.max_memory_mib << 20;
    options.readers = flags.unverified ? ImageReaders::Any : ImageReaders::Checked;
    options.bake.donnelly_method = flags.exact ? DonnellyMethod::ExactCgal : DonnellyMethod::LowerEnvelope;
    if (flags.horizon_sectors)
        options.bake.horizon = HorizonOptions{
            .sectors = *flags.horizon_sectors,
            .min_elevation_deg = flags.horizon_min_elevation_deg.value_or(HorizonOptions{}.min_elevation_deg)};
    else if (flags.horizon_min_elevation_deg)
        throw UsageError("--horizon-min-elevation needs --horizon");
    return options;
}

}  // namespace reliefdf::cli
