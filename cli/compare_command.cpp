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
#include "compare_plot.h"
#include "image_output.h"
#include "number_flag.h"
#include "volume_input.h"
#include "reliefdf/io/atomic_file.h"
#include "reliefdf/reference/exact_ray.h"
#include "reliefdf/bake/relaxed_cone_map.h"
#include "reliefdf/runtime/pom_trace.h"
#include "reliefdf/runtime/relaxed_cone_trace.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/tile_camera.h"
#include "reliefdf/io/volume_io.h"
#include "reliefdf/runtime/volume_schema.h"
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
    double handoff = TraceOptions{}.handoff_cells;
    ExactWalk walk = TraceOptions{}.walk;
    bool json = false;
    std::string heatmap;
    std::string heatmap_scale = "shared";  ///< shared: one ramp for every method; own: each its own 99th percentile
    std::string plot;
    std::vector<int> pom_samples = {8, 50};  ///< min, max (the DirectX SDK sample's)
    /// converge: every method to its own end (ours: stepping to epsilon, then the exact finish);
    /// fixed: exactly `steps` steps and no finish (Donnelly's shader ran 16).
    std::string mode = "converge";
    int steps = TraceOptions{}.fixed_steps;
    bool gpu = false;  ///< also the GLSL tracer under EGL (reliefdf_gl), converge mode
    VolumeReadOptions read;
};

/// How far past the true hit a fixed-step point must be to count as past it, texels: above the
/// rounding of the exact hit's distance, below anything a renderer could show.
constexpr double kPastHitTolerance = 1e-6;

/// A random ray of the comparison, and where it truly first meets the surface.
struct SampleRay {
    double x, y;  ///< entry, texel space
    Direction d;
    double exact;  ///< true first hit distance
};

/// Where the steps go: the breakdown of the converge-mode steps of the file's variants, by the
/// height of each sample point above the surface right below it (texels; the upper edges of the
/// bins, the last open) and by the ray's polar angle (degrees, upper edges; the last bin ends at the
/// cone). docs/step_study.md reads them.
constexpr std::array<double, 6> kHeightBinEdges = {0.5, 1, 2, 4, 8, std::numeric_limits<double>::infinity()};
constexpr std::array<double, 5> kAngleBinEdges = {20, 40, 60, 70, 90};

/// What one method does with one ray.
struct RayResult {
    TraceHit hit;                                          ///< converge mode
    std::array<double, kErrorCurveSteps> error_after_k{};  ///< |t - exact| after k = 1..32 steps
    /// The file's variants: converge-mode steps by the height of their sample point (kHeightBinEdges;
    /// steps beyond the 32 of the trajectory are not counted).
    std::array<int, kHeightBinEdges.size()> steps_at_height{};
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
    if (volume.find(kDonnellyUnsafeGrid)) add(TraceVariant::DonnellyUnsafe);
    if (volume.find(kRefinedUnsafeGrid)) add(TraceVariant::RefinedUnsafe);
    if (methods.empty()) throw Error("'" + map + "' has no donnelly, refined, donnelly_unsafe or refined_unsafe grid");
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
/// The same ray after exactly k steps (ours: no exact finish; the baselines: k steps, then their search).
using TraceFixed = std::function<TraceHit(double x, double y, const Direction& d, int k)>;

/// One method compared, one entry of the method table: everything else (the table, JSON, heat
/// maps, plot) is the same code for all of them.
struct Method {
    std::string name;
    Trace trace;             ///< the table's columns and the heat map
    TraceSteps trace_steps;  ///< the error-after-k curves
    TraceFixed trace_fixed;  ///< --mode fixed
    /// The plot's fetch/error curves: k steps, then the method's own finish (ours: the exact walk).
    TraceFixed trace_budget;
    /// false for the baselines: they have no exact finish, so where the stepping stops is their
    /// answer (stop_t = t) and tunnelling is measured there.
    bool exact_finish = true;
    /// Set for the methods traced in batches (the GLSL tracer): fills one RayResult per ray, instead
    /// of `trace` and `trace_steps` ray by ray. No heat map.
    std::function<void(std::span<const SampleRay> rays, std::span<RayResult> results)> trace_all;
};

/// The name column of the printed tables: as wide as the longest name (the gpu rows'), at least 10.
int name_column_width(const std::vector<Method>& methods) {
    int width = 10;
    for (const Method& m : methods) width = std::max(width, int(m.name.size()));
    return width;
}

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
    TraceHit operator()(double x, double y, const Direction& d, int k) const {
        TraceOptions fixed = converge;
        fixed.mode = TraceMode::FixedSteps;
        fixed.fixed_steps = k;
        return tracer.trace(x, y, d, fixed);
    }
};

/// Sphere tracing of at most k steps (fewer where it converges), then the exact finish.
struct SphereTraceBudget {
    const ReliefTracer& tracer;
    TraceOptions converge;
    TraceHit operator()(double x, double y, const Direction& d, int k) const {
        TraceOptions budget = converge;
        budget.max_steps = k;
        return tracer.trace(x, y, d, budget);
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
            if (is_unsafe(v.variant)) continue;  // CPU only
            TraceOptions options = converge;
            options.variant = v.variant;
            methods.push_back({.name = (filter == gl::TrilinearFilter::Manual ? "gpu_" : "gpu_hw_") + v.name,
                               .trace = {}, .trace_steps = {}, .trace_fixed = {}, .trace_budget = {}, .exact_finish = true,
                               .trace_all = GpuTrace{gpu, options}});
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
        methods.push_back({.name = v.name, .trace = sphere, .trace_steps = sphere, .trace_fixed = sphere,
                           .trace_budget = SphereTraceBudget{scene.tracer, options}, .exact_finish = true, .trace_all = {}});
    }
    const Pom pom{scene.field, scene.volume.shape.depth_texels, pom_options};
    methods.push_back({.name = "pom", .trace = pom, .trace_steps = each_k(pom), .trace_fixed = pom, .trace_budget = pom,
                       .exact_finish = false, .trace_all = {}});
    const RelaxedCones cones{scene.relaxed};
    methods.push_back({.name = "relaxed_cone", .trace = cones, .trace_steps = each_k(cones), .trace_fixed = cones,
                       .trace_budget = cones, .exact_finish = false, .trace_all = {}});
    return methods;
}

/// The q-quantile of `sorted` (ascending): the element at floor(q n), the last one past the end.
template <class T>
T quantile(const std::vector<T>& sorted, double q) {
    return sorted[std::min(sorted.size() - 1, std::size_t(q * double(sorted.size())))];
}

struct Stats {
    std::vector<int> steps;
    std::vector<int> fetches;
    long tunneled = 0;
    double error_sum = 0, error_max = 0;
    std::vector<double> error_after;  ///< mean |t - exact| after k fixed steps, k = 1..32
    bool breakdown = false;           ///< the two below are filled (the file's variants)
    std::array<double, kHeightBinEdges.size()> steps_at_height{};
    struct AngleBin {
        double rays = 0, steps = 0, fetches = 0;
    };
    std::array<AngleBin, kAngleBinEdges.size()> by_angle{};
};

nlohmann::json summarize(Stats& s, std::size_t rays) {
    std::sort(s.steps.begin(), s.steps.end());
    const auto pct = [&](double q) { return quantile(s.steps, q); };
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
    if (s.breakdown) {
        nlohmann::json heights = nlohmann::json::array(), angles = nlohmann::json::array();
        for (std::size_t b = 0; b < kHeightBinEdges.size(); ++b)
            heights.push_back({{"min", b == 0 ? 0.0 : kHeightBinEdges[b - 1]},
                               {"max", std::isfinite(kHeightBinEdges[b]) ? nlohmann::json(kHeightBinEdges[b]) : nlohmann::json()},
                               {"mean_steps", s.steps_at_height[b] / double(rays)}});
        for (std::size_t a = 0; a < kAngleBinEdges.size(); ++a) {
            const Stats::AngleBin& bin = s.by_angle[a];
            angles.push_back({{"min_deg", a == 0 ? 0.0 : kAngleBinEdges[a - 1]}, {"max_deg", kAngleBinEdges[a]},
                              {"rays", bin.rays}, {"mean_steps", bin.rays > 0 ? bin.steps / bin.rays : 0.0},
                              {"mean_fetches", bin.rays > 0 ? bin.fetches / bin.rays : 0.0}});
        }
        j["steps_by_height"] = heights;
        j["by_angle"] = angles;
    }
    return j;
}

constexpr int kHeatmapSize = 256;

/// Fetch counts (steps plus the exact finish's cells; the baselines' reads) of a perspective view of
/// the tile (TileCamera: 45 degrees up, 30 around, looking at its centre); every pixel's ray is
/// traced from where it enters the top plane, by the method's converge-mode trace.
std::vector<int> heatmap_fetches(const Trace& trace, const VolumeShape& shape) {
    constexpr int kSize = kHeatmapSize;
    const TileCamera camera(shape.width, shape.height);
    std::vector<int> steps(std::size_t(kSize) * kSize, -1);
    tbb::parallel_for(0, kSize, [&](int py) {
        for (int px = 0; px < kSize; ++px) {
            const std::optional<ViewRay> r = camera.ray(px, py, kSize);
            if (!r || r->x < 0 || r->y < 0 || r->x > shape.width || r->y > shape.height) continue;
            steps[std::size_t(py) * kSize + px] = trace(r->x, r->y, r->d).fetches;
        }
    });
    return steps;
}

/// --heatmap PREFIX: PREFIX-<method>.png for every method, each with a colour bar and its name, and
/// PREFIX-sheet.png with all of them side by side. On the shared scale (the largest of the views'
/// 99th percentiles) equal colours mean equal fetch counts across the methods.
void write_heatmaps(const std::vector<Method>& methods, const VolumeShape& shape, const CompareArgs& args) {
    std::vector<std::vector<int>> fetches;
    int shared = 1;
    for (const Method& method : methods) {
        fetches.push_back(heatmap_fetches(method.trace, shape));
        shared = std::max(shared, heatmap_scale(fetches.back()));
    }
    std::vector<OIIO::ImageBuf> images;
    for (std::size_t m = 0; m < methods.size(); ++m) {
        const bool own = args.heatmap_scale == "own";
        const int scale = own ? heatmap_scale(fetches[m]) : shared;
        images.push_back(fetch_heatmap(fetches[m], kHeatmapSize, kHeatmapSize, scale,
                                       methods[m].name + ": fetches per pixel" + (own ? " (own scale)" : "")));
        write_png(images.back(), args.heatmap + "-" + methods[m].name + ".png");
    }
    OIIO::ImageBuf sheet = side_by_side(images);
    write_png(sheet, args.heatmap + "-sheet.png");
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

/// `field`: the surface, for the breakdown by height of the file's variants (whose k-step traces are
/// the first k steps of their converge-mode trace); null for the baselines.
RayResult trace_ray(const Method& method, const SampleRay& r, const HeightField* field) {
    RayResult result;
    result.hit = method.trace(r.x, r.y, r.d);
    if (!method.exact_finish) result.hit.stop_t = result.hit.t;
    std::array<double, kErrorCurveSteps> t_after;
    method.trace_steps(r.x, r.y, r.d, t_after);
    for (std::size_t k = 0; k < t_after.size(); ++k) result.error_after_k[k] = std::abs(t_after[k] - r.exact);
    if (field != nullptr)
        for (int k = 0; k < std::min(result.hit.steps, kErrorCurveSteps); ++k) {
            const double t = k == 0 ? 0.0 : t_after[std::size_t(k - 1)];  // where step k + 1 samples
            const double height = field->depth_at_texel(r.x + t * r.d.x, r.y + t * r.d.y) - t * r.d.z;
            std::size_t bin = 0;
            while (height >= kHeightBinEdges[bin] && bin + 1 < kHeightBinEdges.size()) ++bin;
            ++result.steps_at_height[bin];
        }
    return result;
}

/// Traces every ray with `method` and sums up; the rays in order, so that the sums do not depend
/// on the threads.
Stats measure(const Method& method, const std::vector<SampleRay>& rays, double epsilon, const HeightField& field) {
    std::vector<RayResult> results(rays.size());
    const HeightField* breakdown = method.exact_finish && !method.trace_all ? &field : nullptr;
    if (method.trace_all)
        method.trace_all(rays, results);
    else
        tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) { results[i] = trace_ray(method, rays[i], breakdown); });
    Stats s;
    s.error_after.assign(kErrorCurveSteps, 0.0);
    s.breakdown = breakdown != nullptr;
    for (std::size_t i = 0; i < rays.size(); ++i) {
        const TraceHit& h = results[i].hit;
        for (std::size_t b = 0; b < kHeightBinEdges.size(); ++b) s.steps_at_height[b] += results[i].steps_at_height[b];
        const double theta = degrees(polar_angle(rays[i].d));
        std::size_t a = 0;
        while (theta >= kAngleBinEdges[a] && a + 1 < kAngleBinEdges.size()) ++a;
        s.by_angle[a].rays += 1;
        s.by_angle[a].steps += h.steps;
        s.by_angle[a].fetches += h.fetches;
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

/// What one method does with the rays in --mode fixed.
struct FixedStats {
    std::vector<double> errors;  ///< |t - exact| per ray, after exactly N steps
    std::vector<int> fetches;
    long past_hit = 0;  ///< rays whose point lies more than kPastHitTolerance beyond the true hit
};

FixedStats measure_fixed(const Method& method, const std::vector<SampleRay>& rays, int steps) {
    std::vector<TraceHit> hits(rays.size());
    tbb::parallel_for(std::size_t(0), rays.size(),
                      [&](std::size_t i) { hits[i] = method.trace_fixed(rays[i].x, rays[i].y, rays[i].d, steps); });
    FixedStats s;
    for (std::size_t i = 0; i < rays.size(); ++i) {
        s.errors.push_back(std::abs(hits[i].t - rays[i].exact));
        s.fetches.push_back(hits[i].fetches);
        s.past_hit += hits[i].t > rays[i].exact + kPastHitTolerance;
    }
    return s;
}

nlohmann::ordered_json summarize_fixed(FixedStats s) {
    std::sort(s.errors.begin(), s.errors.end());
    const auto pct = [&](double q) { return quantile(s.errors, q); };
    double error = 0, fetches = 0;
    for (double e : s.errors) error += e;
    for (int f : s.fetches) fetches += f;
    const double rays = double(s.errors.size());
    nlohmann::ordered_json j;
    j["mean_error"] = error / rays;
    j["p50_error"] = pct(0.5);
    j["p99_error"] = pct(0.99);
    j["max_error"] = s.errors.back();
    j["past_hit"] = s.past_hit;
    j["past_hit_share"] = double(s.past_hit) / rays;
    j["mean_fetches"] = fetches / rays;
    return j;
}

/// The header both modes' JSON and tables start with.
nlohmann::ordered_json run_header(const CompareArgs& args) {
    nlohmann::ordered_json j;
    j["rays"] = args.rays;
    j["mode"] = args.mode;
    if (args.mode == "fixed") j["steps"] = args.steps;
    j["epsilon"] = args.epsilon;
    j["handoff_cells"] = args.handoff;
    j["walk"] = std::string(to_string(args.walk));
    j["seed"] = args.seed;
    j[kParamMaxAngleDeg] = args.max_angle;  // the rays' cone, in the unit and name a refined grid records its own
    j["map"] = args.map;
    j["pom_samples"] = args.pom_samples;
    return j;
}

/// --mode fixed: the error after exactly N steps, and how many rays are already past the surface.
void report_fixed(const CompareArgs& args, const std::vector<Method>& methods, std::vector<FixedStats> stats) {
    nlohmann::ordered_json j = run_header(args);
    j["variants"] = nlohmann::ordered_json::object();
    for (std::size_t m = 0; m < methods.size(); ++m) j["variants"][methods[m].name] = summarize_fixed(std::move(stats[m]));
    if (args.json) {
        std::cout << j.dump(2) << "\n";
        return;
    }
    std::printf("%d rays, exactly %d steps and no exact finish (POM: %d linear samples, relaxed cones: %d cone steps, "
                "each then its own search), cone %g degrees, seed %u\n",
                args.rays, args.steps, args.steps, args.steps, args.max_angle, args.seed);
    const int width = name_column_width(methods);
    std::printf("%-*s %12s %11s %10s %10s %10s %9s\n", width, "variant", "mean fetches", "mean error", "p50 error", "p99 error",
                "max error", "past hit");
    for (const auto& [name, v] : j["variants"].items())
        std::printf("%-*s %12.2f %11.2e %10.2e %10.2e %10.2e %8.2f%%\n", width, name.c_str(), v["mean_fetches"].get<double>(),
                    v["mean_error"].get<double>(), v["p50_error"].get<double>(), v["p99_error"].get<double>(),
                    v["max_error"].get<double>(), 100 * v["past_hit_share"].get<double>());
}

/// The budgets of the plot's fetch/error curves.
constexpr std::array<int, 12> kBudgets = {1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64};

/// The method's mean fetches and mean and p99 error at each budget of kBudgets, with its own finish.
std::vector<BudgetPoint> budget_curve(const Method& method, const std::vector<SampleRay>& rays) {
    std::vector<BudgetPoint> curve;
    std::vector<double> errors(rays.size());
    std::vector<int> fetches(rays.size());
    for (const int k : kBudgets) {
        tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) {
            const TraceHit h = method.trace_budget(rays[i].x, rays[i].y, rays[i].d, k);
            errors[i] = std::abs(h.t - rays[i].exact);
            fetches[i] = h.fetches;
        });
        BudgetPoint p{.k = k};
        for (std::size_t i = 0; i < rays.size(); ++i) {
            p.mean_fetches += fetches[i];
            p.mean_error += errors[i];
        }
        p.mean_fetches /= double(rays.size());
        p.mean_error /= double(rays.size());
        std::sort(errors.begin(), errors.end());
        p.p99_error = quantile(errors, 0.99);
        curve.push_back(p);
    }
    return curve;
}

/// Prints the results: JSON with --json, else a table of the same numbers. `stats` by value, as
/// summarize sorts the step counts.
void report(const CompareArgs& args, const std::vector<Method>& methods, std::vector<Stats> stats, const std::string& renderer) {
    nlohmann::ordered_json j = run_header(args);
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
    const int width = name_column_width(methods);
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
    converge.handoff_cells = args.handoff;
    converge.walk = args.walk;
    PomOptions pom;
    pom.min_samples = args.pom_samples[0];
    pom.max_samples = args.pom_samples[1];
    std::vector<Method> methods = method_table(scene, converge, pom);
    std::string renderer;
    if (args.gpu) add_gpu_methods(scene, converge, methods, renderer);  // before the rays: no context, no work
    const std::vector<SampleRay> rays = draw_rays(scene, args);

    if (args.mode == "fixed") {
        std::vector<FixedStats> fixed;
        for (const Method& method : methods) fixed.push_back(measure_fixed(method, rays, args.steps));
        report_fixed(args, methods, std::move(fixed));
        return 0;
    }
    std::vector<Stats> stats;
    for (const Method& method : methods) {
        stats.push_back(measure(method, rays, args.epsilon, scene.field));
    }
    // Heat maps and the plot's curves trace ray by ray: the CPU's methods only.
    std::vector<Method> per_ray;
    for (const Method& method : methods)
        if (!method.trace_all) per_ray.push_back(method);
    if (!args.heatmap.empty()) write_heatmaps(per_ray, scene.volume.shape, args);
    if (!args.plot.empty()) {
        std::vector<PlotSeries> series;
        for (std::size_t m = 0; m < methods.size(); ++m)
            if (!methods[m].trace_all)
                series.push_back({methods[m].name, stats[m].error_after, stats[m].steps, budget_curve(methods[m], rays)});
        write_compare_plot(series, converge.max_steps, args.plot);
    }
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
    add_number(cmd, "--handoff", args->handoff, 0.0, 1e6,
               "Hand off to the exact cell walk once a sphere step advances less than this many walk cells (0: at --epsilon)")
        ->capture_default_str();
    cmd->add_option_function<std::string>(
           "--walk", [args](const std::string& text) { args->walk = *parse_exact_walk(text); },
           "The exact finish: visit every cell the ray crosses, or skip blocks of cells by a min-depth pyramid")
        ->check(CLI::Validator([](const std::string& text) { return parse_exact_walk(text) ? std::string() : "expected cells or pyramid"; },
                               "{cells,pyramid}"))
        ->default_str(std::string(to_string(args->walk)));
    cmd->add_option("--mode", args->mode,
                    "converge: each method to its end (ours: stepping to --epsilon, then the exact finish); fixed: "
                    "exactly --steps steps and no exact finish, reporting the error and the rays already past the hit")
        ->check(CLI::IsMember({"converge", "fixed"}))
        ->capture_default_str();
    add_number(cmd, "--steps", args->steps, 1, 4096, "--mode fixed: steps per ray (Donnelly's shader: 16)")->capture_default_str();
    cmd->add_flag("--json", args->json, "Print JSON instead of a table");
    cmd->add_option("--heatmap", args->heatmap,
                    "Write PREFIX-<variant>.png fetch-count heat maps of a perspective view, and PREFIX-sheet.png with all of them");
    cmd->add_option("--heatmap-scale", args->heatmap_scale,
                    "shared: one colour scale for every variant (the largest 99th percentile); own: each its own")
        ->check(CLI::IsMember({"shared", "own"}))
        ->capture_default_str();
    cmd->add_option("--plot", args->plot,
                    "Write a PNG: error after k fixed steps, step histograms, and mean and p99 error against fetches "
                    "with each method's own finish");
    cmd->add_flag("--gpu", args->gpu,
                  "Also trace every variant with the GLSL tracer in a headless OpenGL 4.3 context (rows gpu_<variant> with "
                  "manual trilinear lookups, gpu_hw_<variant> with hardware ones); converge mode, no heat maps or plot curves of those");
    cmd->add_option("--pom-samples", args->pom_samples, "POM baseline: MIN,MAX linear samples (by view angle)")
        ->delimiter(',')
        ->expected(2)
        ->check(number_in(1, 4096))
        ->capture_default_str();
    return [args, cmd] {
        if (!args->plot.empty() && fs::path(args->plot).extension() != ".png") throw UsageError("--plot must name a .png file");
        if (args->pom_samples[0] > args->pom_samples[1]) throw UsageError("--pom-samples: MIN must not exceed MAX");
        if (args->mode == "fixed" && (!args->plot.empty() || !args->heatmap.empty()))
            throw UsageError("--plot and --heatmap show converge mode; drop --mode fixed for them");
        if (args->mode != "fixed" && cmd->count("--steps") > 0) throw UsageError("--steps needs --mode fixed");
        if (args->mode == "fixed" && args->gpu) throw UsageError("--gpu reports converge mode; drop --mode fixed for it");
        return run_compare(*args);
    };
}

}  // namespace reliefdf::cli
