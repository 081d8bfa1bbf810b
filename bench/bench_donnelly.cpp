// reliefdf_bench_donnelly: times bake_donnelly on one height map and prints one JSON object.
//
// The timed region is the bake_donnelly call alone: building the height map, the HeightField, the
// thread limit and writing the solid all happen outside it, so that a caller comparing against
// another distance transform (bench/run_donnelly_bench.py) can time that one on the same terms.
//
// Usage: reliefdf_bench_donnelly --size N --slices D [--depth R] [--map NAME|FILE] [--threads T]
//                                [--repeat K] [--write-solid PATH]
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <fstream>
#include <iostream>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "reliefdf/bake/donnelly_distance.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/image/height_map_loader.h"
#include "reliefdf/runtime/error.h"
#include "bench_support.h"

namespace {

using reliefdf::Error;

constexpr int kExitUsage = 2;
constexpr int kExitFailure = 1;

struct Args {
    int size = 0;
    int slices = 0;
    std::optional<double> depth;  ///< Unset: size / 16, the CLI's usual relief depth for a tile.
    std::string map = "rocks";
    int threads = 0;  ///< 0 = TBB's default concurrency (all cores this process may use).
    int repeat = 3;
    std::string write_solid;
    int lateral_subdivision = reliefdf::DonnellyOptions{}.lateral_subdivision;
    double interpolate_slices = reliefdf::DonnellyOptions{}.interpolate_slices_up_to;
};

/// The solid the baker measures distance to at voxel centres, as uint8 (1 = free, 0 = solid), z-major
/// like the volume. The test mirrors the baker's: the slice-centre depth in float against the float
/// sample depth, so that the solid is bit-for-bit the zero set of the bake (checked by the caller).
std::vector<std::uint8_t> voxelise(const reliefdf::HeightField& field, const reliefdf::VolumeShape& shape) {
    std::vector<std::uint8_t> free(shape.voxel_count());
    const std::vector<float>& depth = field.depths();
    const std::size_t slice = std::size_t(shape.width) * std::size_t(shape.height);
    for (int k = 0; k < shape.slices; ++k) {
        const float z = float(shape.slice_depth(k));
        std::uint8_t* out = free.data() + std::size_t(k) * slice;
        for (std::size_t p = 0; p < slice; ++p) out[p] = z >= depth[p] ? 0 : 1;
    }
    return free;
}

void write_raw(const std::string& path, const std::vector<std::uint8_t>& data) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw Error("cannot open '" + path + "' for writing");
    out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
    out.close();
    if (!out) throw Error("cannot write '" + path + "'");
}

int run(const Args& args) {
    reliefdf::VolumeShape shape;
    shape.width = shape.height = args.size;
    shape.slices = args.slices;
    shape.depth_texels = args.depth.value_or(args.size / 16.0);

    const reliefdf::HeightField field(args.size, args.size,
                                      reliefdf::heights_to_depths(reliefdf::bench::load_heights(args.map, args.size), shape.depth_texels, false),
                                      reliefdf::WrapMode::Repeat);

    // global_control rejects 0; resolve "all" to the count TBB would use anyway, and report it.
    const int threads = args.threads > 0 ? args.threads : tbb::info::default_concurrency();
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));

    reliefdf::DonnellyOptions options;
    options.lateral_subdivision = args.lateral_subdivision;
    options.interpolate_slices_up_to = args.interpolate_slices;
    std::vector<double> times;
    std::vector<float> volume;
    for (int r = 0; r < args.repeat; ++r) {
        // Free the previous result first, so that its deallocation is not timed either.
        volume = std::vector<float>();
        const auto t0 = std::chrono::steady_clock::now();
        volume = reliefdf::bake_donnelly(field, shape, options);
        const auto t1 = std::chrono::steady_clock::now();
        times.push_back(std::chrono::duration<double>(t1 - t0).count());
    }
    const double best = *std::min_element(times.begin(), times.end());

    nlohmann::ordered_json j;
    j["map"] = args.map;
    j["size"] = args.size;
    j["slices"] = args.slices;
    j["depth"] = shape.depth_texels;
    j["threads"] = threads;
    j["voxels"] = shape.voxel_count();
    j["best_s"] = best;
    j["median_s"] = reliefdf::bench::median(times);
    j["mvox_per_s"] = double(shape.voxel_count()) / best / 1e6;
    j["repeat"] = args.repeat;
    j["times_s"] = times;

    if (!args.write_solid.empty()) {
        const std::vector<std::uint8_t> free = voxelise(field, shape);
        // The comparison with a voxel EDT is only meaningful on the solid the bake saw: its zero set.
        std::size_t mismatches = 0;
        for (std::size_t p = 0; p < free.size(); ++p) mismatches += (volume[p] == 0.0f) != (free[p] == 0);
        j["solid_voxels"] = std::size_t(std::count(free.begin(), free.end(), std::uint8_t{0}));
        j["solid_matches_bake"] = mismatches == 0;
        if (mismatches)
            std::cerr << "reliefdf_bench_donnelly: warning: " << mismatches
                      << " voxels differ between the written solid and the bake's zero set\n";
        write_raw(args.write_solid, free);
    }
    std::cout << j.dump() << "\n";
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Args args;
    CLI::App app{"Times reliefdf::bake_donnelly (best and median of --repeat runs) and prints one JSON object",
                 "reliefdf_bench_donnelly"};
    app.add_option("--size", args.size, "Tile width and height N, texels")->required()->check(CLI::Range(1, 16384));
    app.add_option("--slices", args.slices, "Slices D")->required()->check(CLI::Range(1, 65536));
    app.add_option("--depth", args.depth, "Relief depth R, texels (default N/16)")->check(CLI::PositiveNumber);
    app.add_option("--map", args.map, "bricks|rocks|studs|dunes (generated at N, as data/make_samples.cpp does) or an image file (resampled to N)")
        ->capture_default_str();
    app.add_option("--threads", args.threads, "TBB threads, 0 = all")->capture_default_str()->check(CLI::Range(0, 4096));
    app.add_option("--repeat", args.repeat, "Timed bakes K")->capture_default_str()->check(CLI::Range(1, 1000));
    app.add_option("--lateral-subdivision", args.lateral_subdivision, "DonnellyOptions::lateral_subdivision")
        ->capture_default_str()
        ->check(CLI::Range(1, 8));
    app.add_option("--interpolate-slices", args.interpolate_slices, "DonnellyOptions::interpolate_slices_up_to (0 = off)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1e6));
    app.add_option("--write-solid", args.write_solid,
                   "Write the solid as raw uint8 (1 = free, 0 = solid), z-major: index (k*N + j)*N + i");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : kExitUsage;
    }

    try {
        return run(args);
    } catch (const std::bad_alloc&) {
        std::cerr << "reliefdf_bench_donnelly: error: out of memory (lower --size or --slices)\n";
    } catch (const std::exception& e) {
        std::cerr << "reliefdf_bench_donnelly: error: " << e.what() << "\n";
    }
    return kExitFailure;
}
