// `reliefdf info`: what a baked volume holds.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "reliefdf/runtime/angles.h"
#include "reliefdf/io/volume_io.h"

namespace reliefdf::cli {
namespace {

namespace fs = std::filesystem;

struct InfoArgs {
    std::string file;
    bool json = false;
    VolumeReadOptions read;
};

nlohmann::json to_json(const Parameters& params) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [key, value] : params) std::visit([&, &k = key](const auto& v) { j[k] = v; }, value);
    return j;
}

std::string format_parameters(const Parameters& params) {
    std::string text;
    for (const auto& [key, value] : params) text += (text.empty() ? "" : ", ") + key + "=" + to_string(value);
    return text.empty() ? "-" : text;
}

std::string mebibytes(double bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f MiB", bytes / (1024.0 * 1024.0));
    return buf;
}

int run_info(const InfoArgs& args) {
    const fs::path path(args.file);
    const Volume volume = read_volume(path, args.read);
    const VolumeShape& s = volume.shape;
    std::error_code ec;
    const auto file_bytes = fs::file_size(path, ec);
    const std::size_t horizon_values = volume.horizon ? volume.horizon->values().size() : 0;
    const std::size_t memory_bytes = (s.voxel_count() * volume.grids.size() + horizon_values) * sizeof(float);
    const VolumeFormat kind = *volume_format_from_path(path);
    const char* format = kind == VolumeFormat::Vdb ? "vdb" : kind == VolumeFormat::Exr ? "exr"
                                                                                       : "ktx2";

    if (args.json) {
        nlohmann::json j;
        j["file"] = path.string();
        j["format"] = format;
        j["format_version"] = volume.format_version;
        // What the file stores per grid value: 32 (floats), 16 (halves) or 8 (a .ktx2's R8_UNORM).
        j["value_bits"] = volume.value_bits;
        j["file_bytes"] = ec ? 0 : file_bytes;
        j["width"] = s.width;
        j["height"] = s.height;
        j["slices"] = s.slices;
        j["depth_texels"] = s.depth_texels;
        j["slice_thickness_texels"] = s.slice_thickness();
        j["wrap"] = std::string(to_string(volume.wrap));
        j["source"] = volume.source;
        j["bake"] = to_json(volume.bake);
        j["memory_bytes"] = memory_bytes;
        // The height samples exact hits are computed against (format 2); 0 in older files.
        j["surface_samples"] = volume.surface_depth.size();
        if (volume.horizon) {
            const auto [lo, hi] = std::ranges::minmax(volume.horizon->values());
            j["horizon"] = {{"sectors", volume.horizon->sectors()},
                            {"min_elevation_deg", degrees(volume.horizon->min_elevation())},
                            {"min_tangent", lo},
                            {"max_tangent", hi}};
        } else {
            j["horizon"] = nullptr;
        }
        j["grids"] = nlohmann::json::array();
        for (const Grid& g : volume.grids) {
            const GridStats st = compute_stats(g);
            j["grids"].push_back({{"name", g.name}, {"min", st.min}, {"max", st.max}, {"mean", st.mean}, {"safe", is_safe(g)}, {"parameters", to_json(g.parameters)}});
        }
        std::cout << j.dump(2) << "\n";
        return 0;
    }

    std::cout << "file:    " << printable(path.string()) << " (" << format << ", " << volume.value_bits << "-bit values, "
              << (ec ? 0 : file_bytes) << " bytes)\n"
              << "volume:  " << s.width << " x " << s.height << " x " << s.slices << " voxels, depth "
              << s.depth_texels << " texels (slice " << s.slice_thickness() << " texels), wrap "
              << to_string(volume.wrap) << "\n"
              << "source:  " << printable(volume.source) << " (" << format_parameters(volume.bake) << ")\n"
              << "memory:  " << mebibytes(double(memory_bytes)) << " as dense float32\n";
    if (volume.surface_depth.empty()) {
        std::cout << "surface: none (a format 1 file: no exact final hits)\n";
    } else {
        const auto [lo, hi] = std::minmax_element(volume.surface_depth.begin(), volume.surface_depth.end());
        std::cout << "surface: " << s.width << " x " << s.height << " depth samples, " << *lo << " to " << *hi << " texels\n";
    }
    if (volume.horizon) {
        const auto [lo, hi] = std::ranges::minmax(volume.horizon->values());
        std::cout << "horizon: " << volume.horizon->sectors() << " azimuths, tangent " << lo << " to " << hi
                  << ", answers above " << degrees(volume.horizon->min_elevation()) << " degrees\n";
    }
    for (const Grid& g : volume.grids) {
        const GridStats st = compute_stats(g);
        std::printf("grid %-10s min %.6g  max %.6g  mean %.6g texels  %s(%s)\n", g.name.c_str(), st.min, st.max,
                    st.mean, is_safe(g) ? "" : "UNSAFE: can step through the relief ", format_parameters(g.parameters).c_str());
    }
    return 0;
}

}  // namespace

std::function<int()> add_info_command(CLI::App& app) {
    auto args = std::make_shared<InfoArgs>();
    CLI::App* cmd = app.add_subcommand("info", "Describe a baked volume: dimensions, parameters, per-grid statistics");
    cmd->set_version_flag("--version", "reliefdf " RELIEFDF_VERSION);
    cmd->add_option("file", args->file, "A .vdb, .exr or .ktx2 volume written by reliefdf bake")->required();
    cmd->add_flag("--json", args->json, "Print JSON instead of text");
    add_unverified_flag(cmd, args->read);
    return [args] { return run_info(*args); };
}

}  // namespace reliefdf::cli
