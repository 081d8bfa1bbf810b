// The GLSL tracer (runtime/shaders/reliefdf_trace.glsl), run by reliefdf_gl in a surfaceless EGL
// context (llvmpipe without a GPU), held ray by ray against ReliefTracer::trace_batch and the CGAL
// exact hit, on every sample map of data/ and every variant, with each trilinear switch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include "reliefdf/gl/gpu_tracer.h"
#include "reliefdf/relief_tracer.h"
#include "sample_maps.h"
#include "test_support.h"

namespace reliefdf {
namespace {

using gl::GpuTracer;
using gl::TrilinearFilter;

/// Rays per map and variant: the CPU, the GPU and the exact caster all see the same ones.
constexpr std::size_t kRays = 100000;
/// Sample maps are baked at this size: the same relief as data/*.png, at 32² x 8 slices, R = 4.
constexpr int kMapSize = 32;

/// Hit points of the float shader and the double tracer agree to this, texels. Both finish on the
/// same triangle; the shader's positions carry float rounding of ~2^-24 x (tile + travel), about
/// 4e-6 texel per operation here, over up to 64 steps and the finish, whose interpolation divides by
/// the gap's change along the ray (small for grazing rays, up to 88 degrees here). The largest
/// deviation measured is 7e-5 texel; 1e-3 is far below anything a wrong step or a wrong triangle
/// gives, and below the 8-bit margin m/128 (6e-3 texel here) that a lookup above the free length
/// would overshoot by.
constexpr double kHitTolerance = 1e-3;
/// Float rounding of a stop point, texels: the stepping may stop this far past the exact hit.
constexpr double kStopTolerance = 1e-4;

struct GpuScene {
    std::unique_ptr<test::Scene> scene;
    std::unique_ptr<ReliefTracer> cpu;
    std::vector<std::pair<double, double>> entries;
    std::vector<Direction> dirs;
    std::vector<double> exact;  ///< CGAL first hit of each ray
};

test::TestMap sample_map(const samples::SampleMap& map) {
    const std::vector<std::uint16_t> pixels = samples::render_u16(map.height, kMapSize);
    test::TestMap m{std::string(map.name), kMapSize, kMapSize, std::vector<float>(pixels.size())};
    for (std::size_t i = 0; i < pixels.size(); ++i) m.heights[i] = float(pixels[i]) * (1.0f / 65535);
    return m;
}

/// Every sample map (repeat), and bricks once more with clamp: baked once for all tests.
const std::vector<GpuScene>& scenes() {
    static const std::vector<GpuScene> all = [] {
        std::vector<GpuScene> out;
        RefinedOptions refined;
        refined.binning.bands = 2;
        refined.binning.sectors = 4;
        refined.directions = 48;
        std::vector<std::pair<test::TestMap, WrapMode>> maps;
        for (const samples::SampleMap& map : samples::kSampleMaps) maps.emplace_back(sample_map(map), WrapMode::Repeat);
        maps.emplace_back(sample_map(samples::kSampleMaps[0]), WrapMode::Clamp);
        maps.back().first.name += "_clamp";
        unsigned seed = 1;
        for (auto& [map, wrap] : maps) {
            GpuScene g;
            g.scene = std::make_unique<test::Scene>(map, wrap, 4.0, test::SceneOptions{.slices = 8, .refined = refined,
                                                                                      .max_ray_angle = radians(88)});
            g.scene->volume.surface_depth = g.scene->field->depths();
            g.cpu = std::make_unique<ReliefTracer>(g.scene->volume, *g.scene->field);
            std::mt19937 rng(seed++);
            std::uniform_real_distribution<double> u(0, 1);
            for (std::size_t i = 0; i < kRays; ++i) {
                // Rounded to float first: the shader reads floats, and both tracers must trace the same ray.
                Direction d = sample_cone_direction(radians(i % 10 == 0 ? 88 : 80), rng);
                d = {double(float(d.x)), double(float(d.y)), double(float(d.z))};
                g.entries.emplace_back(double(float(u(rng) * map.width)), double(float(u(rng) * map.height)));
                g.dirs.push_back(d);
                g.exact.push_back(g.scene->exact(g.entries.back().first, g.entries.back().second, d));
            }
            out.push_back(std::move(g));
        }
        return out;
    }();
    return all;
}

double distance(const TraceHit& a, const TraceHit& b) { return std::hypot(a.x - b.x, a.y - b.y, a.z - b.z); }

constexpr TraceVariant kVariants[] = {TraceVariant::Donnelly, TraceVariant::Refined, TraceVariant::Cones};

/// The shader with `filter` against the C++ tracer in converge mode: zero tunnelled rays (the
/// stepping never stops more than epsilon past the CGAL hit, as `reliefdf compare` counts them),
/// every ray converged to a hit within kHitTolerance of the C++ tracer's, and, with `steps_equal`,
/// the step counts of at least 99 % of the rays equal.
void check_converge(TrilinearFilter filter, bool steps_equal, gl::VolumeTexture texture = gl::VolumeTexture::Texture3D) {
    for (const GpuScene& g : scenes()) {
        SCOPED_TRACE(g.scene->name);
        GpuTracer gpu(g.scene->volume, gl::GpuTracerOptions{.filter = filter, .texture = texture});
        for (TraceVariant v : kVariants) {
            SCOPED_TRACE(to_string(v));
            TraceOptions o;
            o.variant = v;
            std::vector<TraceHit> cpu(kRays), ours(kRays);
            g.cpu->trace_batch(g.entries, g.dirs, o, cpu);
            gpu.trace_batch(g.entries, g.dirs, o, ours);
            std::size_t tunneled = 0, past = 0, same_steps = 0, far = 0;
            double worst = 0;
            for (std::size_t i = 0; i < kRays; ++i) {
                ASSERT_TRUE(cpu[i].converged);
                ASSERT_TRUE(ours[i].converged) << "ray " << i;
                tunneled += ours[i].stop_t > g.exact[i] + o.epsilon;
                past += ours[i].stop_t > g.exact[i] + kStopTolerance;  // the safe maps' own guarantee
                same_steps += ours[i].steps == cpu[i].steps;
                const double e = distance(ours[i], cpu[i]);
                worst = std::max(worst, e);
                far += e > kHitTolerance;
            }
            std::printf("%s %s %s: steps equal %.4f%%, worst hit difference %.2e texel, %zu beyond\n", g.scene->name.c_str(),
                        std::string(to_string(v)).c_str(), std::string(to_string(filter)).c_str(),
                        100.0 * double(same_steps) / kRays, worst, far);
            EXPECT_EQ(tunneled, 0u);
            EXPECT_EQ(past, 0u);
            EXPECT_EQ(far, 0u) << "worst " << worst;
            if (steps_equal) {
                EXPECT_GE(double(same_steps), 0.99 * kRays);
            }
        }
    }
}

TEST(GpuTracer, ManualTrilinearTakesTheCppStepsAndFindsTheSameExactHitsWithoutTunnelling) {
    check_converge(TrilinearFilter::Manual, true);
}

TEST(GpuTracer, HardwareTrilinearWithTheWeightMarginNeverTunnelsAndFindsTheSameHits) {
    check_converge(TrilinearFilter::Hardware, false);
}

TEST(GpuTracer, EmulatedEightBitWeightsWithTheMarginNeverTunnelAndFindTheSameHits) {
    check_converge(TrilinearFilter::Emulated8Bit, false);
}

}  // namespace
}  // namespace reliefdf
