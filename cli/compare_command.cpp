// `reliefdf compare`: step counts and hit errors of every map variant in a file (and of the
// baselines), on the same random rays, against the exact first hit (CGAL AABB tree).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "image_output.h"
#include "number_flag.h"
#include "volume_input.h"
#include "reliefdf/atomic_file.h"
#include "reliefdf/bake/exact_ray.h"
#include "reliefdf/bake/relaxed_cone_map.h"
#include "reliefdf/pom_trace.h"
#include "reliefdf/relaxed_cone_trace.h"
#include "reliefdf/relief_tracer.h"
#include "reliefdf/tile_camera.h"
#include "reliefdf/volume_io.h"
#include "reliefdf/volume_schema.h"
#if RELIEFDF_HAVE_GL
#include "reliefdf/gl/gpu_tracer.h"
#endif

namespace reliefdf::cli {
namespace {

namespace fs = std::filesystem;
constexpr int kErrorCurveSteps = 32;

struct CompareArgs {
    std::string map;
    int rays = 100000;
    unsigned seed = 1;
    double max_angle = 80;
    double epsilon = 0.05;
    bool json = false;
    std::string heatmap;
    std::string plot;
    std::vector<int> pom_samples = {8, 50};  ///< min, max (the DirectX SDK sample's)
    bool gpu = false;                        ///< also the GLSL tracer under EGL (reliefdf_gl)
    VolumeReadOptions read;
};

/// A random ray of the comparison, and where it truly first meets the surface.
struct SampleRay {
    double x, y;  ///< entry, texel space
    Direction d;
    double exact;  ///< true first hit distance
};

/// What one method does with one ray.
struct RayResult {
    TraceHit hit;                                          ///< converge mode
    std::array<double, kErrorCurveSteps> error_after_k{};  ///< |t - exact| after k = 1..32 steps
};

/// A ReliefTracer variant the file has: its name in the output, and the grid it steps.
struct TracerVariant {
    std::string name;
    TraceVariant variant;
};

/// The variants of `volume` that `tracer` can step, in output order. Throws when there are none.
std::vector<TracerVariant> tracer_variants(const Volume& volume, const ReliefTracer& tracer, const std::string& map) {
    std::vector<TracerVariant> methods;
    auto add = [&](TraceVariant v) { methods.push_back({std::string(to_string(v)), v}); };
    if (volume.find(kDonnellyGrid)) add(TraceVariant::Donnelly);
    if (volume.find(kRefinedGrid)) add(TraceVariant::Refined);
    if (tracer.binning()) add(TraceVariant::Cones);
    if (methods.empty()) throw Error("'" + map + "' has neither a donnelly nor a refined grid");
    return methods;
}

/// What the methods trace: the file's volume, the surface it was baked from, the tracer over both,
/// and the relaxed cone map of the same surface. The methods refer into it, so it is not copied.
struct Scene {
    Scene(const std::string& map, const VolumeReadOptions& options)
        : volume(read_volume_with_surface(map, options, "compare")),
          field(volume.shape.width, volume.shape.height, volume.surface_depth, volume.wrap),
          tracer(tracer_for(volume, field, map)),
          variants(tracer_variants(volume, tracer, map)),  // a file without grids fails before the bake
          cone_ratios(bake_relaxed_cone_map(field)),
          relaxed(field, cone_ratios) {}
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;

    const Volume volume;
    const HeightField field;
    const ReliefTracer tracer;
    const std::vector<TracerVariant> variants;
    const std::vector<float> cone_ratios;
    const RelaxedConeTracer relaxed;
};

/// A converge-mode trace of the ray entering the top plane at texel (x, y) along d.
using Trace = std::function<TraceHit(double x, double y, const Direction& d)>;
/// The same ray stopped after k steps, for k = 1..t_after.size(): t_after[k - 1] = its t.
using TraceSteps = std::function<void(double x, double y, const Direction& d, std::span<double> t_after)>;

/// One method compared, one entry of the method table: everything else (the table, JSON, heat
/// maps, plot) is the same code for all of them.
struct Method {
    std::string name;
    Trace trace;             ///< the table's columns and the heat map
    TraceSteps trace_steps;  ///< the error-after-k curves
    /// false for the baselines: they have no exact finish, so where the stepping stops is their
    /// answer (stop_t = t) and tunnelling is measured there.
    bool exact_finish = true;
    /// Set for the methods traced in batches (the GLSL tracer): fills one RayResult per ray, instead
    /// of `trace` and `trace_steps` ray by ray. No heat map.
    std::function<void(std::span<const SampleRay> rays, std::span<RayResult> results)> trace_all;
};

// The kernels of the entries. Each is called with (x, y, d) for its converge-mode trace; the
// baselines with a step count k as well, for a k-step trace.

/// Sphere tracing through one of the file's grids, with the exact finish.
struct SphereTrace {
    const ReliefTracer& tracer;
    TraceOptions converge;  ///< with the variant to step
    TraceHit operator()(double x, double y, const Direction& d) const { return tracer.trace(x, y, d, converge); }
    /// One recorded trajectory per ray gives all k at the cost of one trace.
    void operator()(double x, double y, const Direction& d, std::span<double> t_after) const {
        tracer.trajectory(x, y, d, converge.variant, t_after);
    }
};

/// POM (DirectX SDK sample: --pom-samples linear samples by view angle, 8 bisections).
struct Pom {
    const HeightField& field;
    double depth_texels;
    PomOptions options;
    TraceHit operator()(double x, double y, const Direction& d) const {
        return pom_trace(field, depth_texels, x, y, d, options);
    }
    /// k linear samples at any view angle, then the bisections.
    TraceHit operator()(double x, double y, const Direction& d, int k) const {
        PomOptions o = options;
        o.min_samples = o.max_samples = k;
        return pom_trace(field, depth_texels, x, y, d, o);
    }
};

/// Relaxed cone stepping (GPU Gems 3 ch. 18: 15 cone steps, 8 binary steps).
struct RelaxedCones {
    const RelaxedConeTracer& tracer;
    TraceHit operator()(double x, double y, const Direction& d) const { return tracer.trace(x, y, d); }
    /// k cone steps, then the binary search.
    TraceHit operator()(double x, double y, const Direction& d, int k) const {
        RelaxedConeTraceOptions o;
        o.cone_steps = k;
        return tracer.trace(x, y, d, o);
    }
};

/// TraceSteps of a baseline: a k-step trace of its own for every k. They cannot share one
/// trajectory, since each ends with a search over what its k steps traversed.
template <class Kernel>
TraceSteps each_k(Kernel kernel) {
    return [kernel](double x, double y, const Direction& d, std::span<double> t_after) {
        for (std::size_t k = 1; k <= t_after.size(); ++k) t_after[k - 1] = kernel(x, y, d, int(k)).t;
    };
}

#if RELIEFDF_HAVE_GL
/// The GLSL tracer under EGL for one variant and trilinear switch, on all rays at once: the
/// converge-mode traces, then one fixed-step batch per k for the error curves.
struct GpuTrace {
    std::shared_ptr<gl::GpuTracer> gpu;
    TraceOptions converge;
    void operator()(std::span<const SampleRay> rays, std::span<RayResult> results) const {
        std::vector<std::pair<double, double>> entries(rays.size());
        std::vector<Direction> dirs(rays.size());
        for (std::size_t i = 0; i < rays.size(); ++i) entries[i] = {rays[i].x, rays[i].y}, dirs[i] = rays[i].d;
        std::vector<TraceHit> hits(rays.size());
        gpu->trace_batch(entries, dirs, converge, hits);
        for (std::size_t i = 0; i < rays.size(); ++i) results[i].hit = hits[i];
        TraceOptions fixed = converge;
        fixed.mode = TraceMode::FixedSteps;
        for (int k = 1; k <= kErrorCurveSteps; ++k) {
            fixed.fixed_steps = k;
            gpu->trace_batch(entries, dirs, fixed, hits);
            for (std::size_t i = 0; i < rays.size(); ++i)
                results[i].error_after_k[std::size_t(k - 1)] = std::abs(hits[i].t - rays[i].exact);
        }
    }
};

/// The file's variants once more through the GLSL tracer: "gpu_<variant>" with the manual
/// trilinear lookups, "gpu_hw_<variant>" with the texture unit's (minus the 8-bit weight margin).
void add_gpu_methods(const Scene& scene, const TraceOptions& converge, std::vector<Method>& methods, std::string& renderer) {
    for (const gl::TrilinearFilter filter : {gl::TrilinearFilter::Manual, gl::TrilinearFilter::Hardware}) {
        auto gpu = std::make_shared<gl::GpuTracer>(scene.volume, gl::GpuTracerOptions{.filter = filter});
        renderer = gpu->renderer();
        for (const TracerVariant& v : scene.variants) {
            TraceOptions options = converge;
            options.variant = v.variant;
            methods.push_back({.name = (filter == gl::TrilinearFilter::Manual ? "gpu_" : "gpu_hw_") + v.name,
                               .trace = {}, .trace_steps = {}, .exact_finish = true, .trace_all = GpuTrace{gpu, options}});
        }
    }
}
#else
void add_gpu_methods(const Scene&, const TraceOptions&, std::vector<Method>&, std::string&) {
    throw Error("--gpu: this reliefdf was built without reliefdf_gl (EGL and libepoxy were not found)");
}
#endif

/// The method table: the file's tracer variants, then the baselines on the same surface.
std::vector<Method> method_table(const Scene& scene, const TraceOptions& converge, const PomOptions& pom_options) {
    std::vector<Method> methods;
    for (const TracerVariant& v : scene.variants) {
        TraceOptions options = converge;
        options.variant = v.variant;
        const SphereTrace sphere{scene.tracer, options};
        methods.push_back({.name = v.name, .trace = sphere, .trace_steps = sphere, .exact_finish = true, .trace_all = {}});
    }
    const Pom pom{scene.field, scene.volume.shape.depth_texels, pom_options};
    methods.push_back({.name = "pom", .trace = pom, .trace_steps = each_k(pom), .exact_finish = false, .trace_all = {}});
    const RelaxedCones cones{scene.relaxed};
    methods.push_back({.name = "relaxed_cone", .trace = cones, .trace_steps = each_k(cones), .exact_finish = false, .trace_all = {}});
    return methods;
}

struct Stats {
    std::vector<int> steps;
    std::vector<int> fetches;
    long tunneled = 0;
    double error_sum = 0, error_max = 0;
    std::vector<double> error_after;  ///< mean |t - exact| after k fixed steps, k = 1..32
};

nlohmann::json summarize(Stats& s, std::size_t rays) {
    std::sort(s.steps.begin(), s.steps.end());
    auto pct = [&](double q) { return s.steps[std::min(s.steps.size() - 1, std::size_t(q * double(s.steps.size())))]; };
    double steps = 0, fetches = 0;
    for (int v : s.steps) steps += v;
    for (int v : s.fetches) fetches += v;
    nlohmann::json j;
    j["mean_steps"] = steps / double(rays);
    j["p50_steps"] = pct(0.5);
    j["p90_steps"] = pct(0.9);
    j["p99_steps"] = pct(0.99);
    j["max_steps"] = s.steps.back();
    j["mean_fetches"] = fetches / double(rays);
    j["tunneled"] = s.tunneled;
    j["mean_error"] = s.error_sum / double(rays);
    j["max_error"] = s.error_max;
    j["error_after_steps"] = s.error_after;
    return j;
}

/// Fetch counts (steps plus the exact finish's cells; the baselines' reads) of a perspective view of
/// the tile (TileCamera: 45 degrees up, 30 around, looking at its centre); every pixel's ray is
/// traced from where it enters the top plane, by the method's converge-mode trace.
void write_heatmap(const Trace& trace, const VolumeShape& shape, const std::string& path) {
    constexpr int kSize = 256;
    const TileCamera camera(shape.width, shape.height);
    std::vector<int> steps(std::size_t(kSize) * kSize, -1);
    tbb::parallel_for(0, kSize, [&](int py) {
        for (int px = 0; px < kSize; ++px) {
            const std::optional<ViewRay> r = camera.ray(px, py, kSize);
            if (!r || r->x < 0 || r->y < 0 || r->x > shape.width || r->y > shape.height) continue;
            steps[std::size_t(py) * kSize + px] = trace(r->x, r->y, r->d).fetches;
        }
    });
    write_fetch_heatmap(steps, kSize, kSize, path);
}

/// A TrueType font for the plot's labels: DejaVu Sans (Debian's fonts-dejavu-core, which the
/// install script pulls in), else whatever OIIO finds by that name. Empty when there is none.
std::string label_font() {
    for (const char* path : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/local/share/fonts/DejaVuSans.ttf"})
        if (fs::exists(path)) return path;
    return "DejaVuSans";
}

/// Error after k steps per method (left, log scale) and step histograms (right), one colour per
/// method, with titles, axis ticks and a legend. Without a usable font the labels are left out
/// (render_text fails softly) and the curves are still drawn.
void write_plot(const std::vector<Method>& methods, const std::vector<Stats>& stats, int max_steps, const std::string& path) {
    constexpr int W = 1000, H = 480, left_pad = 70, gap = 80, top = 40, bottom = H - 110;
    const int panel = (W - left_pad - gap - 30) / 2;
    OIIO::ImageBuf image(OIIO::ImageSpec(W, H, 3, OIIO::TypeDesc::UINT8));
    const float white[3] = {1, 1, 1}, grey[3] = {0.6f, 0.6f, 0.6f}, black[3] = {0.1f, 0.1f, 0.1f};
    OIIO::ImageBufAlgo::fill(image, white);
    const std::string font = label_font();
    auto text = [&](int x, int y, const std::string& s, int size, OIIO::ImageBufAlgo::TextAlignX ax) {
        OIIO::ImageBufAlgo::render_text(image, x, y, s, size, font, black, ax, OIIO::ImageBufAlgo::TextAlignY::Center);
    };
    using AX = OIIO::ImageBufAlgo::TextAlignX;
    const int left0 = left_pad, left1 = left_pad + panel + gap;
    for (int left : {left0, left1}) {
        OIIO::ImageBufAlgo::render_line(image, left, bottom, left + panel, bottom, grey);
        OIIO::ImageBufAlgo::render_line(image, left, top, left, bottom, grey);
    }
    text(left0 + panel / 2, top - 20, "mean |t - t_exact| after k fixed steps (texels, log)", 15, AX::Center);
    text(left1 + panel / 2, top - 20, "share of rays by step count (converge mode)", 15, AX::Center);
    text(left0 + panel / 2, bottom + 38, "k (steps; POM: linear samples, relaxed cones: cone steps)", 14, AX::Center);
    text(left1 + panel / 2, bottom + 38, "steps to converge", 14, AX::Center);

    // Left: decades from 1e-3 texel up to the largest error after one step.
    double max_error = 1e-2;
    for (const Stats& s : stats) max_error = std::max(max_error, s.error_after.front());
    const int lo_decade = -3, hi_decade = int(std::ceil(std::log10(max_error)));
    auto ey = [&](double e) {
        const double f = (std::log10(std::max(e, 1e-3)) - lo_decade) / double(hi_decade - lo_decade);
        return int(bottom - f * (bottom - top));
    };
    auto kx = [&](int k) { return left0 + (k - 1) * panel / (kErrorCurveSteps - 1); };
    for (int d = lo_decade; d <= hi_decade; ++d) {
        const int y = ey(std::pow(10.0, d));
        OIIO::ImageBufAlgo::render_line(image, left0 - 5, y, left0, y, grey);
        text(left0 - 8, y, "1e" + std::to_string(d), 13, AX::Right);
    }
    for (int k : {1, 8, 16, 24, 32}) {
        OIIO::ImageBufAlgo::render_line(image, kx(k), bottom, kx(k), bottom + 5, grey);
        text(kx(k), bottom + 16, std::to_string(k), 13, AX::Center);
    }
    // Right: steps 0..max_steps, shares up to the highest bar of any method.
    std::vector<std::vector<double>> hists;
    double peak = 1e-9;
    for (const Stats& st : stats) {
        std::vector<double> hist(std::size_t(max_steps) + 1, 0);
        for (int s : st.steps) hist[std::size_t(std::clamp(s, 0, max_steps))] += 1;
        for (double& h : hist) h /= std::max<std::size_t>(1, st.steps.size());
        peak = std::max(peak, *std::max_element(hist.begin(), hist.end()));
        hists.push_back(std::move(hist));
    }
    auto sx = [&](int s) { return left1 + s * panel / max_steps; };
    auto hy = [&](double share) { return int(bottom - share / peak * (bottom - top)); };
    for (int s : {0, max_steps / 4, max_steps / 2, 3 * max_steps / 4, max_steps}) {
        OIIO::ImageBufAlgo::render_line(image, sx(s), bottom, sx(s), bottom + 5, grey);
        text(sx(s), bottom + 16, std::to_string(s), 13, AX::Center);
    }
    for (double share : {0.0, peak / 2, peak}) {
        OIIO::ImageBufAlgo::render_line(image, left1 - 5, hy(share), left1, hy(share), grey);
        text(left1 - 8, hy(share), std::to_string(int(std::lround(100 * share))) + "%", 13, AX::Right);
    }

    // Okabe & Ito's colour-blind-safe palette. Methods often coincide (refined = donnelly on most
    // maps), so earlier ones are drawn wider and later ones on top: every curve stays visible.
    static const float palette[][3] = {{0.00f, 0.45f, 0.70f}, {0.90f, 0.62f, 0.00f}, {0.00f, 0.62f, 0.45f},
                                       {0.84f, 0.37f, 0.00f}, {0.80f, 0.47f, 0.65f}, {0.34f, 0.71f, 0.91f},
                                       {0.94f, 0.89f, 0.26f}, {0.0f, 0.0f, 0.0f}};
    constexpr std::size_t kColours = std::size(palette);
    for (std::size_t m = 0; m < methods.size(); ++m) {
        const OIIO::cspan<float> rgb(palette[m % kColours], 3);
        const int width = int(std::min<std::size_t>(methods.size() - 1 - m, 3));
        auto line = [&](int x0, int y0, int x1, int y1) {
            for (int o = -width; o <= width; ++o) OIIO::ImageBufAlgo::render_line(image, x0, y0 + o, x1, y1 + o, rgb);
        };
        for (int k = 1; k < kErrorCurveSteps; ++k)
            line(kx(k), ey(stats[m].error_after[std::size_t(k - 1)]), kx(k + 1), ey(stats[m].error_after[std::size_t(k)]));
        for (int s = 0; s < max_steps; ++s) line(sx(s), hy(hists[m][std::size_t(s)]), sx(s + 1), hy(hists[m][std::size_t(s + 1)]));
        // Legend along the bottom: a swatch and the method's name.
        const int lx = left0 + int(m) * 150, ly = H - 30;
        OIIO::ImageBufAlgo::fill(image, rgb, OIIO::ROI(lx, lx + 24, ly - 6, ly + 6));
        text(lx + 30, ly, methods[m].name, 14, AX::Left);
    }
    write_png(image, path);
}

/// `args.rays` random rays from `args.seed` (entry uniform on the tile, direction uniform over the
/// cone), each with its exact first hit.
std::vector<SampleRay> draw_rays(const Scene& scene, const CompareArgs& args) {
    const VolumeShape& shape = scene.volume.shape;
    const double max_angle = radians(args.max_angle);
    const ExactRayCaster exact(scene.field, shape.depth_texels * std::tan(max_angle) + 2);
    std::vector<SampleRay> rays(std::size_t(args.rays));
    std::mt19937_64 rng(args.seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (SampleRay& r : rays) {
        r.d = sample_cone_direction(max_angle, rng);
        r.x = u(rng) * shape.width;
        r.y = u(rng) * shape.height;
    }
    tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) {
        rays[i].exact = exact.first_hit(reliefdf::Ray::entering(rays[i].x, rays[i].y, rays[i].d));
    });
    return rays;
}

RayResult trace_ray(const Method& method, const SampleRay& r) {
    RayResult result;
    result.hit = method.trace(r.x, r.y, r.d);
    if (!method.exact_finish) result.hit.stop_t = result.hit.t;
    std::array<double, kErrorCurveSteps> t_after;
    method.trace_steps(r.x, r.y, r.d, t_after);
    for (std::size_t k = 0; k < t_after.size(); ++k) result.error_after_k[k] = std::abs(t_after[k] - r.exact);
    return result;
}

/// Traces every ray with `method` and sums up; the rays in order, so that the sums do not depend
/// on the threads.
Stats measure(const Method& method, const std::vector<SampleRay>& rays, double epsilon) {
    std::vector<RayResult> results(rays.size());
    if (method.trace_all)
        method.trace_all(rays, results);
    else
        tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) { results[i] = trace_ray(method, rays[i]); });
    Stats s;
    s.error_after.assign(kErrorCurveSteps, 0.0);
    for (std::size_t i = 0; i < rays.size(); ++i) {
        const TraceHit& h = results[i].hit;
        s.steps.push_back(h.steps);
        s.fetches.push_back(h.fetches);
        s.tunneled += h.stop_t > rays[i].exact + epsilon;
        const double error = h.hit ? std::abs(h.t - rays[i].exact) : std::numeric_limits<double>::infinity();
        s.error_sum += error;
        s.error_max = std::max(s.error_max, error);
        for (int k = 0; k < kErrorCurveSteps; ++k)
            s.error_after[std::size_t(k)] += results[i].error_after_k[std::size_t(k)] / double(rays.size());
    }
    return s;
}

/// Prints the results: JSON with --json, else a table of the same numbers. `stats` by value, as
/// summarize sorts the step counts.
void report(const CompareArgs& args, const std::vector<Method>& methods, std::vector<Stats> stats, const std::string& renderer) {
    nlohmann::ordered_json j;
    j["rays"] = args.rays;
    j["epsilon"] = args.epsilon;
    j["seed"] = args.seed;
    j[kParamMaxAngleDeg] = args.max_angle;  // the rays' cone, in the unit and name a refined grid records its own
    j["map"] = args.map;
    j["pom_samples"] = args.pom_samples;
    if (args.gpu) j["gpu_renderer"] = renderer;
    j["variants"] = nlohmann::ordered_json::object();
    for (std::size_t m = 0; m < methods.size(); ++m)
        j["variants"][methods[m].name] = summarize(stats[m], std::size_t(args.rays));
    if (args.json) {
        std::cout << j.dump(2) << "\n";
        return;
    }
    std::printf("%d rays, epsilon %g texel, cone %g degrees, seed %u\n", args.rays, args.epsilon, args.max_angle, args.seed);
    if (args.gpu) std::printf("gpu rows: the GLSL tracer on %s (gpu_hw: hardware trilinear)\n", renderer.c_str());
    // The name column as wide as the longest name (the gpu rows'), at least 10.
    int width = 10;
    for (const Method& m : methods) width = std::max(width, int(m.name.size()));
    std::printf("%-*s %10s %5s %5s %5s %5s %12s %9s %11s %10s\n", width, "variant", "mean steps", "p50", "p90", "p99", "max",
                "mean fetches", "tunneled", "mean error", "max error");
    for (const auto& [name, v] : j["variants"].items())
        std::printf("%-*s %10.2f %5d %5d %5d %5d %12.2f %9ld %11.2e %10.2e\n", width, name.c_str(), v["mean_steps"].get<double>(),
                    v["p50_steps"].get<int>(), v["p90_steps"].get<int>(), v["p99_steps"].get<int>(), v["max_steps"].get<int>(),
                    v["mean_fetches"].get<double>(), v["tunneled"].get<long>(), v["mean_error"].get<double>(),
                    v["max_error"].get<double>());
}

int run_compare(const CompareArgs& args) {
    const Scene scene(args.map, args.read);
    TraceOptions converge;
    converge.epsilon = args.epsilon;
    PomOptions pom;
    pom.min_samples = args.pom_samples[0];
    pom.max_samples = args.pom_samples[1];
    std::vector<Method> methods = method_table(scene, converge, pom);
    std::string renderer;
    if (args.gpu) add_gpu_methods(scene, converge, methods, renderer);  // before the rays: no context, no work
    const std::vector<SampleRay> rays = draw_rays(scene, args);

    std::vector<Stats> stats;
    for (const Method& method : methods) {
        stats.push_back(measure(method, rays, args.epsilon));
        if (!args.heatmap.empty() && !method.trace_all)
            write_heatmap(method.trace, scene.volume.shape, args.heatmap + "-" + method.name + ".png");
    }
    if (!args.plot.empty()) write_plot(methods, stats, converge.max_steps, args.plot);
    report(args, methods, std::move(stats), renderer);
    return 0;
}

}  // namespace

std::function<int()> add_compare_command(CLI::App& app) {
    auto args = std::make_shared<CompareArgs>();
    CLI::App* cmd = app.add_subcommand("compare", "Step counts and errors of every variant in a volume, on the same random rays");
    cmd->set_version_flag("--version", "reliefdf " RELIEFDF_VERSION);
    cmd->add_option("map", args->map, "A .vdb or .exr volume written by reliefdf bake (format 2)")->required();
    add_unverified_flag(cmd, args->read);
    add_number(cmd, "--rays", args->rays, 1, 100000000, "Random rays (entry uniform on the tile, direction uniform over the cone)")
        ->capture_default_str();
    add_number(cmd, "--seed", args->seed, 0u, std::numeric_limits<unsigned>::max(),
               "Random seed (the output is deterministic for a seed)")
        ->capture_default_str();
    // The exact reference tiles the surface R tan(angle) far.
    add_number(cmd, "--max-angle", args->max_angle, 0.0, 85.0, "Cone of the random rays, degrees from the downward normal")
        ->capture_default_str();
    add_number(cmd, "--epsilon", args->epsilon, 1e-6, 100.0, "Stop distance of the stepping, and the tunnelling tolerance, texels")
        ->capture_default_str();
    cmd->add_flag("--json", args->json, "Print JSON instead of a table");
    cmd->add_flag("--gpu", args->gpu,
                  "Also trace every variant with the GLSL tracer in a headless OpenGL 4.3 context (rows gpu_<variant> with "
                  "manual trilinear lookups, gpu_hw_<variant> with hardware ones); no heat maps of those");
    cmd->add_option("--heatmap", args->heatmap, "Write PREFIX-<variant>.png step-count heat maps of a perspective view");
    cmd->add_option("--plot", args->plot, "Write a PNG of error-after-k-steps curves and step histograms");
    cmd->add_option("--pom-samples", args->pom_samples, "POM baseline: MIN,MAX linear samples (by view angle)")
        ->delimiter(',')
        ->expected(2)
        ->check(number_in(1, 4096))
        ->capture_default_str();
    return [args] {
        if (!args->plot.empty() && fs::path(args->plot).extension() != ".png") throw UsageError("--plot must name a .png file");
        if (args->pom_samples[0] > args->pom_samples[1]) throw UsageError("--pom-samples: MIN must not exceed MAX");
        return run_compare(*args);
    };
}

}  // namespace reliefdf::cli
