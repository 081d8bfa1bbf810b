// reliefdf_bench_refined: bake time of the refined map (and directional cone maps) against the
// Donnelly bake of the same map, in the same run, plus the memory of the cone maps.
//
// Per map it times bake_donnelly (the default lateral subdivision) and, per cone binning,
// bake_refined (which includes its interior-distance and cross-section bakes). With --rays it then
// sphere-traces the same random rays (entry uniform on the tile, direction uniform over the cone)
// through donnelly - m, the refined map and the cone map of each ray's bin, and reports the steps to
// the stop distance, the exact distance still left to the surface there (CGAL ray cast), and rays
// that passed the surface. One JSON object per line, then Markdown tables.
//
// Usage: reliefdf_bench_refined [--size N] [--slices D] [--maps a,b] [--directions K]
//                               [--binnings 1x1,1x4,2x4] [--max-angle DEG] [--rays N] [--threads T]
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "bench_support.h"
#include "reliefdf/reference/exact_ray.h"
#include "reliefdf/runtime/sphere_trace.h"
#include "reliefdf/bake/donnelly_distance.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/bake/refined_distance.h"

namespace {

struct Args {
    int size = 512;
    int slices = 32;
    double depth = 0;  ///< 0: size / 16
    std::vector<std::string> maps = {"bricks", "rocks", "studs", "dunes"};
    int directions = reliefdf::RefinedOptions{}.directions;
    std::vector<std::string> binnings = {"1x1"};  ///< bands x sectors; 1x1 = no cone maps
    int rays = 0;
    double max_angle_deg = 80;
    int threads = 0;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Variant {
    std::vector<int> steps;
    double remaining = 0;  ///< sum of the exact free length left at the stop
    int tunnelled = 0;
    int capped = 0;
};

nlohmann::ordered_json summarize(Variant& v) {
    std::sort(v.steps.begin(), v.steps.end());
    const std::size_t n = v.steps.size();
    double sum = 0;
    for (int s : v.steps) sum += s;
    nlohmann::ordered_json j;
    j["mean_steps"] = n ? sum / double(n) : 0.0;
    j["p50_steps"] = n ? v.steps[n / 2] : 0;
    j["p90_steps"] = n ? v.steps[std::min(n - 1, n * 9 / 10)] : 0;
    j["max_steps"] = n ? v.steps.back() : 0;
    j["mean_remaining"] = n ? v.remaining / double(n) : 0.0;
    j["tunnelled"] = v.tunnelled;
    j["step_capped"] = v.capped;
    return j;
}

int run(const Args& args) {
    const int threads = args.threads > 0 ? args.threads : tbb::info::default_concurrency();
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    const reliefdf::VolumeShape shape{args.size, args.size, args.slices, args.depth > 0 ? args.depth : args.size / 16.0};
    const double max_angle = reliefdf::radians(args.max_angle_deg);
    std::vector<nlohmann::ordered_json> rows;
    for (const std::string& map : args.maps) {
        const reliefdf::HeightField field(
            args.size, args.size,
            reliefdf::heights_to_depths(reliefdf::bench::load_heights(map, args.size), shape.depth_texels, false),
            reliefdf::WrapMode::Repeat);
        auto t0 = std::chrono::steady_clock::now();
        const std::vector<float> donnelly = reliefdf::bake_donnelly(field, shape);
        const double donnelly_s = seconds_since(t0);
        std::unique_ptr<reliefdf::ExactRayCaster> caster;
        if (args.rays > 0) caster = std::make_unique<reliefdf::ExactRayCaster>(field, shape.depth_texels * std::tan(max_angle) + 2);

        for (const std::string& binning_text : args.binnings) {
            reliefdf::RefinedOptions options;
            options.directions = args.directions;
            options.binning.max_angle = max_angle;
            if (std::sscanf(binning_text.c_str(), "%dx%d", &options.binning.bands, &options.binning.sectors) != 2 ||
                options.binning.bands < 1 || options.binning.sectors < 1)
                throw std::runtime_error("bad --binnings entry '" + binning_text + "' (expected BANDSxSECTORS)");
            t0 = std::chrono::steady_clock::now();
            const reliefdf::RefinedMaps maps = reliefdf::bake_refined(field, shape, donnelly, options);
            const double refined_s = seconds_since(t0);

            // How far above the safe Donnelly floor (donnelly - m) the values sit, on average over
            // free voxels: 0 means the map adds nothing there.
            auto mean_gain = [&](const std::vector<float>& grid) {
                double gain = 0;
                std::size_t free = 0;
                for (std::size_t v = 0; v < donnelly.size(); ++v)
                    if (donnelly[v] > 0) {
                        gain += grid[v] - (donnelly[v] - maps.support_radius_m);
                        ++free;
                    }
                return free ? gain / double(free) : 0.0;
            };
            nlohmann::ordered_json j;
            j["map"] = map;
            j["size"] = args.size;
            j["slices"] = args.slices;
            j["threads"] = threads;
            j["binning"] = binning_text;
            j["sweep_directions"] = maps.sweep_directions;
            j["max_half_angle_deg"] = reliefdf::degrees(maps.max_half_angle);
            j["cone_bins"] = maps.cones.size();
            j["donnelly_s"] = donnelly_s;
            j["refined_s"] = refined_s;
            j["ratio"] = refined_s / donnelly_s;
            j["grid_mb"] = double(shape.voxel_count()) * 4 / 1e6;
            j["cone_maps_mb"] = double(maps.cones.size() * shape.voxel_count()) * 4 / 1e6;
            j["mean_gain_over_safe_donnelly"] = mean_gain(maps.refined);
            double cone_gain = 0;
            for (const auto& cone : maps.cones) cone_gain += mean_gain(cone) / double(maps.cones.size());
            j["cone_mean_gain_over_safe_donnelly"] = cone_gain;

            if (caster) {
                using reliefdf::VolumeSampler;
                const VolumeSampler donnelly_grid(shape, field.wrap(), donnelly.data());
                const VolumeSampler refined_grid(shape, field.wrap(), maps.refined.data());
                std::vector<VolumeSampler> cone_grids;
                for (const auto& cone : maps.cones) cone_grids.emplace_back(shape, field.wrap(), cone.data());
                Variant variants[3];
                std::mt19937 rng(12345);  // the same rays for every binning and map
                std::uniform_real_distribution<double> u(0, 1);
                const double tol = 1e-4 * shape.depth_texels;
                for (int n = 0; n < args.rays; ++n) {
                    const reliefdf::Direction d = reliefdf::sample_cone_direction(max_angle, rng);
                    const double x = u(rng) * shape.width, y = u(rng) * shape.height;
                    const double hit = caster->first_hit(reliefdf::Ray::entering(x, y, d));
                    const VolumeSampler* grids[3] = {&donnelly_grid, &refined_grid,
                                                     cone_grids.empty() ? &refined_grid
                                                                        : &cone_grids[std::size_t(options.binning.bin_of(d))]};
                    for (int k = 0; k < 3; ++k) {
                        reliefdf::SphereTraceOptions trace;
                        trace.value_offset = k == 0 ? maps.support_radius_m : 0.0;
                        const reliefdf::SphereTraceResult r = reliefdf::sphere_trace(*grids[k], shape.depth_texels, x, y, d, trace);
                        variants[k].steps.push_back(r.steps);
                        variants[k].remaining += std::max(0.0, hit - r.t);
                        variants[k].tunnelled += r.t > hit + tol;
                        variants[k].capped += !r.stopped && r.z < shape.depth_texels;
                    }
                }
                j["rays"] = args.rays;
                j["donnelly_minus_m"] = summarize(variants[0]);
                j["refined"] = summarize(variants[1]);
                j["cones"] = summarize(variants[2]);
            }
            std::cout << j.dump() << std::endl;
            rows.push_back(j);
        }
    }
    std::printf("\n| map | volume | binning | directions | Donnelly s | refined s | ratio | cone maps MB | gain refined | gain cones |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& j : rows)
        std::printf("| %s | %d²×%d, R %.0f | %s | %d | %.2f | %.2f | %.1f× | %.0f | %.3f | %.3f |\n", j["map"].get<std::string>().c_str(),
                    args.size, args.slices, shape.depth_texels, j["binning"].get<std::string>().c_str(), j["sweep_directions"].get<int>(),
                    j["donnelly_s"].get<double>(), j["refined_s"].get<double>(), j["ratio"].get<double>(),
                    j["cone_maps_mb"].get<double>(), j["mean_gain_over_safe_donnelly"].get<double>(),
                    j["cone_mean_gain_over_safe_donnelly"].get<double>());
    if (args.rays > 0) {
        std::printf("\n| map | binning | memory (grids) | steps donnelly − m | steps refined | steps cones | left at stop d / r / c | tunnelled d / r / c |\n");
        std::printf("|---|---|---|---|---|---|---|---|\n");
        for (const auto& j : rows) {
            const auto &d = j["donnelly_minus_m"], &r = j["refined"], &c = j["cones"];
            std::printf("| %s | %s | %zu | %.2f (p90 %d) | %.2f (p90 %d) | %.2f (p90 %d) | %.2f / %.2f / %.2f | %d / %d / %d |\n",
                        j["map"].get<std::string>().c_str(), j["binning"].get<std::string>().c_str(),
                        2 + j["cone_bins"].get<std::size_t>(), d["mean_steps"].get<double>(), d["p90_steps"].get<int>(),
                        r["mean_steps"].get<double>(), r["p90_steps"].get<int>(), c["mean_steps"].get<double>(),
                        c["p90_steps"].get<int>(), d["mean_remaining"].get<double>(), r["mean_remaining"].get<double>(),
                        c["mean_remaining"].get<double>(), d["tunnelled"].get<int>(), r["tunnelled"].get<int>(),
                        c["tunnelled"].get<int>());
        }
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Args args;
    CLI::App app{"Times bake_refined against bake_donnelly on the same maps", "reliefdf_bench_refined"};
    app.add_option("--size", args.size, "Tile width and height N (depth N/16)")->capture_default_str()->check(CLI::Range(1, 16384));
    app.add_option("--slices", args.slices, "Slices D")->capture_default_str()->check(CLI::Range(1, 4096));
    app.add_option("--depth", args.depth, "Relief depth R, texels (0: N/16)")->capture_default_str()->check(CLI::Range(0.0, 1e6));
    app.add_option("--maps", args.maps, "Sample map names (bricks, rocks, studs, dunes; wells: bench-only deep cavities) or image files")->delimiter(',')->capture_default_str();
    app.add_option("--directions", args.directions, "Sweep directions (at least)")->capture_default_str()->check(CLI::Range(1, 100000));
    app.add_option("--binnings", args.binnings, "Cone binnings BANDSxSECTORS to bake (1x1: refined only)")
        ->delimiter(',')
        ->capture_default_str();
    app.add_option("--rays", args.rays, "Random rays to sphere-trace per map and binning (0: bake times only)")
        ->capture_default_str()
        ->check(CLI::Range(0, 100000000));
    app.add_option("--max-angle", args.max_angle_deg, "Cone half-angle, degrees")->capture_default_str()->check(CLI::Range(1.0, 89.0));
    app.add_option("--threads", args.threads, "TBB threads, 0 = all")->capture_default_str()->check(CLI::Range(0, 4096));
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    try {
        return run(args);
    } catch (const std::exception& e) {
        std::cerr << "reliefdf_bench_refined: error: " << e.what() << "\n";
        return 1;
    }
}
