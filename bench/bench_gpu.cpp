// reliefdf_bench_gpu: the GLSL tracer in the headless GL harness (reliefdf_gl) against
// ReliefTracer::trace_batch on the same rays in the same run, per sample map: rays/s (converge mode
// with the exact finish; the GPU time includes the rays' upload and the results' readback), and the
// mean steps and fetches of manual and hardware trilinear filtering (the hardware lookups subtract
// the 8-bit weight margin m/128). Under Mesa's llvmpipe the "GPU" is the CPU, so its rays/s say
// nothing about a real GPU.
//
// Usage: reliefdf_bench_gpu [--maps bricks,rocks,...] [--size N] [--slices D] [--rays N] [--variant V]
#include <CLI/CLI.hpp>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <span>
#include <cstdio>
#include <random>

#include "bench_support.h"
#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/gl/gpu_tracer.h"
#include "reliefdf/runtime/relief_tracer.h"

namespace {

struct Row {
    double mrays_per_s = 0, mean_steps = 0, mean_fetches = 0;
};

template <class Trace>
Row measure(std::size_t n, Trace&& trace, std::vector<reliefdf::TraceHit>& hits) {
    // The best of three runs: the machine is shared.
    double best = 1e300;
    for (int run = 0; run < 3; ++run) {
        const auto start = std::chrono::steady_clock::now();
        trace(hits);
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    Row r;
    r.mrays_per_s = double(n) / best / 1e6;
    for (const reliefdf::TraceHit& h : hits) r.mean_steps += h.steps, r.mean_fetches += h.fetches;
    r.mean_steps /= double(n);
    r.mean_fetches /= double(n);
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> maps{"bricks", "rocks", "studs", "dunes"};
    int size = 128, slices = 16, rays = 200000;
    std::string variant_name = "refined";
    CLI::App app{"Times the GLSL tracer under EGL against ReliefTracer::trace_batch", "reliefdf_bench_gpu"};
    app.add_option("--maps", maps)->delimiter(',')->capture_default_str();
    app.add_option("--size", size)->capture_default_str()->check(CLI::Range(1, 4096));
    app.add_option("--slices", slices)->capture_default_str()->check(CLI::Range(1, 1024));
    app.add_option("--rays", rays)->capture_default_str()->check(CLI::Range(1, 4000000));
    app.add_option("--variant", variant_name)->capture_default_str()->check(CLI::IsMember({"donnelly", "refined"}));
    CLI11_PARSE(app, argc, argv);

    using namespace reliefdf;
    TraceOptions options;
    options.variant = *parse_trace_variant(variant_name);
    bool header = false;
    for (const std::string& map : maps) {
        BakeOptions bake;
        bake.slices = slices;
        bake.depth_texels = size / 16.0;
        bake.variant = BakeVariant::Both;
        const HeightField field(size, size, heights_to_depths(bench::load_heights(map, size), bake.depth_texels, false),
                                WrapMode::Repeat);
        Volume volume = bake_volume(field, bake);
        volume.surface_depth = field.depths();
        const ReliefTracer cpu(volume, field);
        gl::GpuTracer manual(volume), hardware(volume, gl::GpuTracerOptions{.filter = gl::TrilinearFilter::Hardware});
        if (!header) {
            std::printf("CPU: %s, %d threads (load %s); GL: %s; %d rays per map, %s, %d^2 x %d, R = %g, 80-degree cone\n\n",
                        bench::cpu_model().c_str(), tbb::info::default_concurrency(), bench::load_average().c_str(),
                        manual.renderer().c_str(), rays, variant_name.c_str(), size, slices, bake.depth_texels);
            std::printf(
                "| map | trace_batch Mrays/s, 1 thread | all threads | GLSL manual Mrays/s | GLSL hardware Mrays/s | "
                "steps CPU / manual / hardware | fetches CPU / manual / hardware |\n|---|---|---|---|---|---|---|\n");
            header = true;
        }
        std::vector<std::pair<double, double>> entries(static_cast<std::size_t>(rays));
        std::vector<Direction> dirs(static_cast<std::size_t>(rays));
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> u(0, 1);
        for (std::size_t i = 0; i < entries.size(); ++i) {
            // Float rays, so that both tracers trace the same ones.
            const Direction d = sample_cone_direction(radians(80), rng);
            dirs[i] = {double(float(d.x)), double(float(d.y)), double(float(d.z))};
            entries[i] = {double(float(u(rng) * size)), double(float(u(rng) * size))};
        }
        std::vector<TraceHit> hits(entries.size());
        const Row c = measure(
            entries.size(), [&](std::vector<TraceHit>& h) { cpu.trace_batch(entries, dirs, options, h); }, hits);
        const Row all = measure(
            entries.size(), [&](std::vector<TraceHit>& h) {
                // Chunks of 4096 rays on TBB's threads (trace_batch is thread-safe on disjoint ranges).
                const std::size_t chunk = 4096;
                tbb::parallel_for(std::size_t(0), (entries.size() + chunk - 1) / chunk, [&](std::size_t c) {
                    const std::size_t first = c * chunk, n = std::min(chunk, entries.size() - first);
                    cpu.trace_batch(std::span(entries).subspan(first, n), std::span(dirs).subspan(first, n), options,
                                    std::span(h).subspan(first, n));
                });
            },
            hits);
        const Row m = measure(
            entries.size(), [&](std::vector<TraceHit>& h) { manual.trace_batch(entries, dirs, options, h); }, hits);
        const Row w = measure(
            entries.size(), [&](std::vector<TraceHit>& h) { hardware.trace_batch(entries, dirs, options, h); }, hits);
        std::printf("| %s | %.2f | %.2f | %.2f | %.2f | %.2f / %.2f / %.2f | %.2f / %.2f / %.2f |\n", map.c_str(), c.mrays_per_s,
                    all.mrays_per_s, m.mrays_per_s, w.mrays_per_s, c.mean_steps, m.mean_steps, w.mean_steps, c.mean_fetches, m.mean_fetches,
                    w.mean_fetches);
    }
}
