// The visibility test of visibility-aware EWA: ReliefTracer::visible (the exact cell walk) against the
// horizon map (two lookups), on the sample maps: cost per query, disagreement, and the horizon bake's
// time per sector count. Queries are what EWA asks: height samples near a view ray's hit, toward the
// viewer, 64 samples per direction (one pixel's ellipse), directions from a TileCamera view.
// usage: reliefdf_bench_visibility [--maps bricks,rocks,studs,dunes] [--size 256] [--slices 16]
//                                  [--sectors 16] [--elevations 15,30,60] [--pixels 4096]
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "bench_support.h"
#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/bake/horizon_bake.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/tile_camera.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

/// One EWA-like batch: a direction toward the viewer and the samples of one ellipse around a hit.
struct Batch {
    reliefdf::Direction toward_viewer;
    std::vector<std::pair<long, long>> samples;
};

}  // namespace

int main(int argc, char** argv) {
    using namespace reliefdf;
    CLI::App app("Visibility queries: exact trace against the horizon map");
    std::vector<std::string> maps = {"bricks", "rocks", "studs", "dunes"};
    std::vector<double> elevations = {15, 30, 60};
    int size = 256, slices = 16, sectors = 16, pixels = 4096;
    app.add_option("--maps", maps)->delimiter(',');
    app.add_option("--elevations", elevations)->delimiter(',');
    app.add_option("--size", size);
    app.add_option("--slices", slices);
    app.add_option("--sectors", sectors);
    app.add_option("--pixels", pixels, "View rays per map and elevation");
    CLI11_PARSE(app, argc, argv);

    std::string command;
    for (int a = 0; a < argc; ++a) command += (a ? " " : "") + std::string(argv[a]);
    std::printf("# %s\n# %s, one thread for the queries; %dx%d maps, depth size/16, %d slices, %d sectors\n\n", command.c_str(),
                bench::cpu_model().c_str(), size, size, slices, sectors);
    std::printf("| map | elevation | queries | hidden (trace) | disagree | horizon says visible, trace hidden | trace, cell walk ns/query | trace ns/query | horizon ns/query | speed-up | unanswerable |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<std::string> bake_rows;
    for (const std::string& map : maps) {
        const double depth = size / 16.0;
        const HeightField field(size, size, heights_to_depths(bench::load_heights(map, size), depth, false), WrapMode::Repeat);
        BakeOptions bake;
        bake.slices = slices;
        bake.depth_texels = depth;
        const Volume volume = bake_volume(field, bake);
        const ReliefTracer tracer(volume, field);
        const Clock::time_point bake_start = Clock::now();
        const HorizonMap horizon = bake_horizon_map(field, {.sectors = sectors});
        bake_rows.push_back("| " + map + " | " + std::to_string(sectors) + " | " + std::to_string(seconds_since(bake_start)) + " |");
        for (const double elevation : elevations) {
            // The view rays of a 64x64 frame's pixels, subsampled to `pixels` at random; each ellipse:
            // the 8x8 samples around its hit.
            const TileCamera camera(size, size, radians(elevation), radians(30), radians(60), 1.2);
            std::mt19937 rng(7);
            std::uniform_real_distribution<double> u(0, 1);
            std::vector<Batch> batches;
            while (int(batches.size()) < pixels) {
                const std::optional<ViewRay> ray = camera.ray_through(u(rng) * 512, u(rng) * 512, 512, 512);
                if (!ray) continue;
                const TraceHit hit = tracer.trace(ray->x, ray->y, ray->d);
                if (!hit.hit) continue;
                Batch b{{-ray->d.x, -ray->d.y, -ray->d.z}, {}};
                for (long dj = -4; dj < 4; ++dj)
                    for (long di = -4; di < 4; ++di) b.samples.emplace_back(long(std::floor(hit.x)) + di, long(std::floor(hit.y)) + dj);
                batches.push_back(std::move(b));
            }
            std::vector<char> traced, walked, looked_up;
            long unanswerable = 0;
            // The exact trace with the plain cell walk (no pyramid), for the pyramid's speed-up; the same answers.
            Clock::time_point start = Clock::now();
            for (const Batch& b : batches)
                for (const auto& [i, j] : b.samples)
                    walked.push_back(tracer.visible(i + 0.5, j + 0.5, field.sample(i, j), b.toward_viewer, ExactWalk::Cells));
            const double cells_seconds = seconds_since(start);
            start = Clock::now();
            for (const Batch& b : batches)
                for (const auto& [i, j] : b.samples)
                    traced.push_back(tracer.visible(i + 0.5, j + 0.5, field.sample(i, j), b.toward_viewer));
            const double trace_seconds = seconds_since(start);
            start = Clock::now();
            for (const Batch& b : batches) {
                const HorizonQuery q = horizon.query(b.toward_viewer);
                for (const auto& [i, j] : b.samples) {
                    const std::optional<bool> v = horizon.visible(i, j, q);
                    unanswerable += !v;
                    looked_up.push_back(v ? *v : tracer.visible(i + 0.5, j + 0.5, field.sample(i, j), b.toward_viewer));
                }
            }
            const double horizon_seconds = seconds_since(start);
            long hidden = 0, disagree = 0, leaks = 0;
            for (std::size_t k = 0; k < traced.size(); ++k) {
                hidden += !traced[k];
                disagree += traced[k] != looked_up[k];
                leaks += looked_up[k] && !traced[k];
            }
            if (walked != traced) {
                std::fprintf(stderr, "the cell walk and the pyramid walk disagree on %s at %g degrees\n", map.c_str(), elevation);
                return 1;
            }
            const double n = double(traced.size());
            std::printf("| %s | %g° | %.0f | %.1f%% | %.2f%% | %.2f%% | %.0f | %.0f | %.0f | %.1f | %.2f%% |\n", map.c_str(), elevation,
                        n, 100 * hidden / n, 100 * disagree / n, 100 * leaks / n, 1e9 * cells_seconds / n, 1e9 * trace_seconds / n,
                        1e9 * horizon_seconds / n, trace_seconds / horizon_seconds, 100 * unanswerable / n);
        }
    }
    std::printf("\nHorizon-map bake (TBB, all cores):\n\n| map | sectors | seconds |\n|---|---|---|\n");
    for (const std::string& row : bake_rows) std::printf("%s\n", row.c_str());
    return 0;
}
