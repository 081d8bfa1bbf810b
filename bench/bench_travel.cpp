// reliefdf_bench_travel: how far grazing rays travel before they hit, which is what the default of
// TraceOptions::max_travel_depths rests on (docs/algorithms.md "The bound on a trace's work"). For
// each sample map it traces, without a bound, the view rays of perspective views of the tile (the
// renderer's camera at low elevations, the horizon in view) and random rays just below the horizontal,
// and prints the horizontal travel of their hits in relief depths R: quantiles, and how many rays a
// bound of 64, 256 and 1024 R would cut short.
//
// Usage: reliefdf_bench_travel [--maps a,b] [--size N] [--slices D] [--frame N] [--elevations 10,15,20]
//                              [--grazing 1,0.1,0.01] [--rays N]
#include <CLI/CLI.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "bench_support.h"
#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/tile_camera.h"

namespace {

using namespace reliefdf;

/// One traced ray: the horizontal travel of its hit in relief depths (NaN: no ray there), its fetches.
struct Travel {
    double depths = std::numeric_limits<double>::quiet_NaN();
    int fetches = 0;
};

/// One row: the horizontal travel of the rays' hits, in relief depths, and the most fetches a ray took.
void print_row(const std::string& map, const std::string& rays, const std::vector<Travel>& traced) {
    std::vector<double> travel;
    int fetches = 0;
    for (const Travel& t : traced)
        if (!std::isnan(t.depths)) travel.push_back(t.depths), fetches = std::max(fetches, t.fetches);
    std::sort(travel.begin(), travel.end());
    auto quantile = [&](double q) { return travel[std::min(travel.size() - 1, std::size_t(q * double(travel.size())))]; };
    auto beyond = [&](double k) { return long(travel.end() - std::upper_bound(travel.begin(), travel.end(), k)); };
    std::printf("| %s | %s | %zu | %.3g | %.3g | %.4g | %.4g | %ld | %ld | %ld | %d |\n", map.c_str(), rays.c_str(), travel.size(),
                quantile(0.5), quantile(0.99), quantile(0.999), travel.back(), beyond(64), beyond(256), beyond(1024), fetches);
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> maps{"bricks", "rocks", "studs", "dunes"};
    int size = 256, slices = 16, frame = 512, rays = 3000;
    std::vector<double> elevations{10, 15, 20}, grazing{1, 0.1, 0.01};
    CLI::App app{"How far grazing rays travel before their hit", "reliefdf_bench_travel"};
    app.add_option("--maps", maps)->delimiter(',')->capture_default_str();
    app.add_option("--size", size)->capture_default_str()->check(CLI::Range(1, 16384));
    app.add_option("--slices", slices)->capture_default_str()->check(CLI::Range(1, 4096));
    app.add_option("--frame", frame, "Views: frame x frame pixels")->capture_default_str()->check(CLI::Range(1, 8192));
    app.add_option("--elevations", elevations, "Views: camera elevations, degrees (60-degree field of view, 30 around)")
        ->delimiter(',')
        ->capture_default_str()
        ->check(CLI::Range(0.01, 90.0));
    app.add_option("--grazing", grazing, "Random rays this many degrees below the horizontal")
        ->delimiter(',')
        ->capture_default_str()
        ->check(CLI::Range(1e-6, 90.0));
    app.add_option("--rays", rays, "Random rays per grazing angle")->capture_default_str()->check(CLI::Range(1, 10000000));
    CLI11_PARSE(app, argc, argv);

    std::printf("%d² tiles, %d slices, R = %g texels; views %d² at elevations", size, slices, size / 16.0, frame);
    for (double e : elevations) std::printf(" %g°", e);
    std::printf("; %d random rays at each grazing angle. %s, load %s\n\n", rays, bench::cpu_model().c_str(),
                bench::load_average().c_str());
    std::printf("| map | rays | traced | p50 (R) | p99 (R) | p99.9 (R) | max (R) | beyond 64 R | beyond 256 R | beyond 1024 R | max fetches |\n");
    std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const std::string& map : maps) {
        BakeOptions bake;
        bake.slices = slices;
        bake.depth_texels = size / 16.0;
        bake.variant = BakeVariant::Both;
        const HeightField field(size, size, heights_to_depths(bench::load_heights(map, size), bake.depth_texels, false),
                                WrapMode::Repeat);
        const Volume volume = bake_volume(field, bake);
        const ReliefTracer tracer(volume, field);
        TraceOptions unbounded;
        unbounded.max_travel_depths = std::numeric_limits<double>::infinity();
        const double R = bake.depth_texels;
        auto travel_of = [&](double x, double y, const Direction& d) {
            const TraceHit h = tracer.trace(x, y, d, unbounded);
            return Travel{h.hit ? h.t * std::hypot(d.x, d.y) / R : std::numeric_limits<double>::quiet_NaN(), h.fetches};
        };
        for (const double elevation : elevations) {
            const TileCamera camera(size, size, elevation * std::numbers::pi / 180, std::numbers::pi / 6, std::numbers::pi / 3);
            std::vector<Travel> travel(std::size_t(frame) * std::size_t(frame));
            tbb::parallel_for(0, frame, [&](int py) {
                for (int px = 0; px < frame; ++px)
                    if (const std::optional<ViewRay> r = camera.ray(px, py, frame))
                        travel[std::size_t(py) * std::size_t(frame) + std::size_t(px)] = travel_of(r->x, r->y, r->d);
            });
            char label[64];
            std::snprintf(label, sizeof label, "view %g°", elevation);
            print_row(map, label, travel);
        }
        for (const double below : grazing) {
            const double e = below * std::numbers::pi / 180;
            std::mt19937 rng(1);
            std::uniform_real_distribution<double> u(0, 1);
            std::vector<std::pair<double, double>> entries(static_cast<std::size_t>(rays));
            std::vector<Direction> dirs(static_cast<std::size_t>(rays));
            for (int i = 0; i < rays; ++i) {
                const double phi = 2 * std::numbers::pi * u(rng);
                dirs[std::size_t(i)] = {std::cos(e) * std::cos(phi), std::cos(e) * std::sin(phi), std::sin(e)};
                entries[std::size_t(i)] = {u(rng) * size, u(rng) * size};
            }
            std::vector<Travel> travel(static_cast<std::size_t>(rays));
            tbb::parallel_for(std::size_t(0), travel.size(), [&](std::size_t i) {
                travel[i] = travel_of(entries[i].first, entries[i].second, dirs[i]);
            });
            char label[64];
            std::snprintf(label, sizeof label, "random, %g° down", below);
            print_row(map, label, travel);
        }
    }
}
