#include "reliefdf/bake/bake_file.h"

#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "reliefdf/io/atomic_file.h"
#include "reliefdf/image/height_map_loader.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/horizon_map.h"
#include "reliefdf/io/volume_io.h"
#include "reliefdf/runtime/volume_schema.h"
#include "sha256.h"

namespace reliefdf {
namespace {

namespace fs = std::filesystem;

/// Fails before any work when the output could not be written at the end, or not as the options ask.
void check_output_path(const fs::path& out, const FileBakeOptions& options) {
    check_output_location(out);
    check_output_format(out, options);
}

/// The output at `output` when it reads back as a bake of these input bytes, file name and options;
/// nullopt when it is missing, unreadable, damaged or baked from anything else.
std::optional<Volume> up_to_date_output(const fs::path& output, const std::string& source, const std::string& input_sha,
                                        const std::string& options_sha) {
    std::error_code ec;
    if (!fs::is_regular_file(output, ec)) return std::nullopt;
    try {
        Volume volume = read_volume(output);
        const auto recorded = [&](const std::string& key) {
            const auto it = volume.bake.find(key);
            return it != volume.bake.end() && std::holds_alternative<std::string>(it->second)
                       ? std::get<std::string>(it->second)
                       : std::string();
        };
        if (volume.source == source && recorded(kBakeInputSha256) == input_sha &&
            recorded(kBakeOptionsSha256) == options_sha)
            return volume;
    } catch (const std::exception&) {
        // Whatever is there now is replaced by the bake.
    }
    return std::nullopt;
}

FileBakeResult describe(const Volume& volume, bool up_to_date) {
    FileBakeResult result;
    result.up_to_date = up_to_date;
    result.shape = volume.shape;
    for (const Grid& grid : volume.grids) result.grids.push_back(grid.name);
    return result;
}

}  // namespace

/// Bad values and combinations, before any file is touched. The messages name the CLI's flags: the CLI
/// checks each flag's range itself, so what reaches these from it is a combination; other callers
/// (Python) get the same words for the same option.
void check_file_bake_options(const FileBakeOptions& o) {
    const BakeOptions& b = o.bake;
    if (b.slices < 1 || b.slices > kMaxBakeSlices)
        throw std::invalid_argument("--slices " + std::to_string(b.slices) + " is not in [1, " +
                                    std::to_string(kMaxBakeSlices) + "]");
    if (o.depth && !(*o.depth > 0 && *o.depth <= kMaxDepthTexels))
        throw std::invalid_argument("--depth " + to_string(ParameterValue(*o.depth)) + " is not a finite number in (0, " +
                                    to_string(ParameterValue(kMaxDepthTexels)) + "]");
    if (o.resize && (o.resize->first < 1 || o.resize->second < 1 || o.resize->first > kMaxBakeResize ||
                     o.resize->second > kMaxBakeResize))
        throw std::invalid_argument("--resize " + std::to_string(o.resize->first) + "x" + std::to_string(o.resize->second) +
                                    " is not WxH with 1 <= W, H <= " + std::to_string(kMaxBakeResize));
    if (o.channel && (*o.channel < 0 || *o.channel > kMaxBakeChannel))
        throw std::invalid_argument("--channel " + std::to_string(*o.channel) + " is not in [0, " +
                                    std::to_string(kMaxBakeChannel) + "]");
    if (o.bits != 0 && o.bits != 8 && o.bits != 16 && o.bits != 32)
        throw std::invalid_argument("--bits " + std::to_string(o.bits) + " is not 8, 16 or 32");
    if (o.max_voxels < 1) throw std::invalid_argument("--max-voxels must be at least 1");
    if (o.max_memory_bytes < (std::uint64_t(1) << 20)) throw std::invalid_argument("--max-memory must be at least 1 MiB");
    if (b.cone_bins > 0 && b.variant != BakeVariant::Refined && b.variant != BakeVariant::Both)
        throw std::invalid_argument("--cones needs --variant refined or both");
    if (b.cone_bins < 0 || b.cone_sectors < 1 || b.cone_bins % b.cone_sectors != 0)
        throw std::invalid_argument("--cones " + std::to_string(b.cone_bins) + " is not a multiple of --cone-sectors " +
                                    std::to_string(b.cone_sectors));
    if (b.horizon)
        if (auto problem = horizon_parameters_problem(b.horizon->sectors, radians(b.horizon->min_elevation_deg)))
            throw std::invalid_argument("--horizon: " + *problem);
}

void check_bake_sizes(const FileBakeOptions& o, int width, int height, const BakeSource& source, const SizeGuardNames& names) {
    const std::string max_voxels = " more than " + std::string(names.max_voxels) + " " + std::to_string(o.max_voxels);
    const std::uint64_t source_pixels = std::uint64_t(source.width) * std::uint64_t(source.height);
    if (source_pixels > o.max_voxels)
        throw Error(source.name + " is " + std::to_string(source.width) + "x" + std::to_string(source.height) + " = " +
                    std::to_string(source_pixels) + " pixels," + max_voxels);
    // Every grid the file will hold counts: cone maps are a grid each, the horizon map's azimuths a slice each.
    const BakeOptions& b = o.bake;
    const int count = grid_count(b);
    const std::uint64_t plane = std::uint64_t(width) * std::uint64_t(height);
    const std::uint64_t horizon_values = b.horizon ? plane * std::uint64_t(b.horizon->sectors) : 0;
    const std::uint64_t voxels = plane * std::uint64_t(b.slices) * std::uint64_t(count) + horizon_values;
    if (voxels > o.max_voxels)
        throw Error("volume " + std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(b.slices) +
                    (count > 1 ? " in " + std::to_string(count) + " grids" : "") +
                    (b.horizon ? " with a " + std::to_string(b.horizon->sectors) + "-sector horizon map" : "") +
                    " has " + std::to_string(voxels) + " voxels," + max_voxels);
    const std::uint64_t peak_mib = (source.bytes + bake_peak_bytes(width, height, b)) >> 20;
    const std::uint64_t max_memory_mib = o.max_memory_bytes >> 20;
    if (peak_mib > max_memory_mib)
        throw Error("baking " + std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(b.slices) +
                    " (" + to_string(BakeVariants{b.variant, b.unsafe}) +
                    (b.cone_bins > 0 ? ", " + std::to_string(b.cone_bins) + " cone maps" : "") + ") needs about " +
                    std::to_string(peak_mib) + " MiB, more than " + std::string(names.max_memory) + " " +
                    std::to_string(max_memory_mib) + " MiB");
}

void check_output_format(const fs::path& out, const FileBakeOptions& options) {
    const std::optional<VolumeFormat> format = volume_format_from_path(out);
    if (!format)
        throw std::invalid_argument("unknown output extension '" + out.extension().string() + "' for '" + out.string() +
                                    "' (use " + std::string(kVolumeExtensions) + ")");
    // Each format's own precision flag: --half for the float formats, --bits for the texture.
    if (*format == VolumeFormat::Ktx2 && options.half)
        throw std::invalid_argument("--half is for .vdb and .exr outputs; a .ktx2 takes --bits 8, 16 or 32 (default " +
                                    std::to_string(kDefaultKtx2Bits) + ")");
    if (*format != VolumeFormat::Ktx2 && options.bits != 0)
        throw std::invalid_argument("--bits is for .ktx2 outputs; a .vdb or .exr stores 32-bit floats, or halves with --half");
}

std::uint64_t physical_memory_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page_bytes = ::sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || page_bytes <= 0) return std::uint64_t(1) << 60;
    return std::uint64_t(pages) * std::uint64_t(page_bytes);
}

std::string canonical_bake_options(const FileBakeOptions& o) {
    const BakeOptions& b = o.bake;
    // nlohmann::json objects keep their keys sorted, and dump() writes each double in its shortest
    // round-trip form: the same options give the same text on every machine.
    nlohmann::json j;
    j["reliefdf_version"] = RELIEFDF_VERSION;
    j["variant"] = to_string(BakeVariants{b.variant, b.unsafe});
    j["slices"] = b.slices;
    j["depth"] = o.depth ? nlohmann::json(*o.depth) : nlohmann::json();
    j["resize"] = o.resize ? nlohmann::json::array({o.resize->first, o.resize->second}) : nlohmann::json();
    j["channel"] = o.channel ? nlohmann::json(*o.channel) : nlohmann::json();
    j["invert"] = o.invert;
    j["wrap"] = to_string(o.wrap);
    j["exact"] = b.donnelly_method == DonnellyMethod::ExactCgal;
    j["half"] = o.half;
    if (o.bits != 0) j["bits"] = o.bits;  // only when given: the hashes of other bakes stay what they were
    j["lateral_subdivision"] = b.lateral_subdivision;
    j["interpolate_slices"] = b.interpolate_slices_up_to;
    j["max_angle"] = b.max_angle_deg;
    j["directions"] = b.directions;
    j["cones"] = b.cone_bins;
    j["cone_sectors"] = b.cone_sectors;
    // Only when not the default, so that the hashes of equal-band bakes stay what they were.
    if (b.cone_band_spacing != BandSpacing::Equal) j["cone_band_spacing"] = to_string(b.cone_band_spacing);
    if (b.lookup != Lookup::Trilinear) j["lookup"] = to_string(b.lookup);
    j["horizon"] = b.horizon ? nlohmann::json(b.horizon->sectors) : nlohmann::json();
    j["horizon_min_elevation"] = b.horizon ? nlohmann::json(b.horizon->min_elevation_deg) : nlohmann::json();
    return j.dump();
}

FileBakeResult bake_file(const fs::path& input, const fs::path& output, const FileBakeOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    const auto finish = [&](FileBakeResult result) {
        result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return result;
    };
    check_file_bake_options(options);
    check_output_path(output, options);

    // The probe first: it refuses what is not a readable image (a directory, a device) before any byte
    // is hashed.
    const HeightMapInfo info = probe_height_map(input, options.readers);
    const std::string source = input.filename().string();
    const std::string input_sha = detail::sha256_hex_of_file(input);
    const std::string options_sha = detail::sha256_hex(canonical_bake_options(options));
    if (!options.force)
        if (const std::optional<Volume> existing = up_to_date_output(output, source, input_sha, options_sha)) {
            // Nothing is written, so no write sweeps: a killed writer's temporaries go here.
            remove_stale_temporaries(output);
            return finish(describe(*existing, true));
        }

    HeightMapOptions load;
    load.channel = options.channel;
    load.resize = options.resize;
    load.readers = options.readers;
    // Before anything is allocated: the loader allocates the whole source image before any resize. Its
    // decoded float samples, and a resized copy, count against the memory.
    const std::uint64_t image_bytes = std::uint64_t(info.width) * std::uint64_t(info.height) *
                                      std::uint64_t(std::max(info.channels, 1)) * sizeof(float) * 2;
    check_bake_sizes(options, load.resize ? load.resize->first : info.width, load.resize ? load.resize->second : info.height,
                     {"image '" + input.string() + "'", info.width, info.height, image_bytes});
    load.max_pixels = std::max<std::uint64_t>(options.max_voxels, 1);
    const HeightMap map = load_height_map(input, load);
    const double depth = options.depth.value_or(std::max(map.width, map.height) / 16.0);

    BakeOptions bake = options.bake;
    bake.depth_texels = depth;
    bake.source = source;
    bake.source_parameters = source_parameters(info, load, options.invert);
    bake.source_parameters[kBakeInputSha256] = input_sha;
    bake.source_parameters[kBakeOptionsSha256] = options_sha;
    Volume volume;
    {
        const HeightField field(map.width, map.height, heights_to_depths(map.heights, depth, options.invert), options.wrap);
        volume = bake_volume(field, bake);
    }
    write_volume(volume, output, {.half = options.half, .bits = options.bits});
    return finish(describe(volume, false));
}

}  // namespace reliefdf
