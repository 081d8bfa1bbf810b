// The GLSL tracer (runtime/shaders/reliefdf_trace.glsl), run by reliefdf_gl in a surfaceless EGL
// context (llvmpipe without a GPU), held ray by ray against ReliefTracer::trace_batch and the CGAL
// exact hit, on every sample map of data/ and every variant, with each trilinear switch.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "reliefdf/error.h"
#include "reliefdf/gl/gpu_tracer.h"
#include "reliefdf/relief_tracer.h"
#include "reliefdf/surface_hit.h"
#include "reliefdf/volume_schema.h"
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
/// deviation measured is 8e-5 texel; 1e-3 is far below anything a wrong step or a wrong triangle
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
    return {std::string(map.name), kMapSize, kMapSize, samples::render_heights(map.height, kMapSize)};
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

// The inequality the 8-bit margin rests on (docs/gpu.md): with each axis fraction rounded down to
// 1/256, as RELIEFDF_TRILINEAR_EMULATED_8BIT does, the weighted distance of the 8 corners from the
// lookup point stays within m + mu, mu = m / 128; and rounding alone does exceed m (near a cell's
// centre the rounded weights are those of a point beside it), so the margin is needed.
TEST(EightBitWeights, TheMarginCoversTheCornerDistancesOfRoundedWeights) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    for (const double dz : {0.25, 0.5, 1.0, 2.0}) {
        const VolumeShape shape{1, 1, 1, dz};  // one slice dz texels thick: its voxel is 1 x 1 x dz
        const double m = shape.half_voxel_diagonal(), mu = m / 128;
        double worst = -1;
        for (int n = 0; n < 200000; ++n) {
            // Near the centre half the time, where the exact weights' sum is tight (= m).
            const double spread = n % 2 ? 1.0 : 0.02, base = n % 2 ? 0.0 : 0.49;
            const double f[3] = {base + spread * u(rng), base + spread * u(rng), base + spread * u(rng)};
            double q[3], sum = 0;
            for (int a = 0; a < 3; ++a) q[a] = std::floor(f[a] * 256) / 256;
            for (int corner = 0; corner < 8; ++corner) {
                double w = 1, d2 = 0;
                for (int a = 0; a < 3; ++a) {
                    const int bit = corner >> a & 1;
                    w *= bit ? q[a] : 1 - q[a];
                    const double scale = a == 2 ? dz : 1.0;
                    d2 += (bit - f[a]) * (bit - f[a]) * scale * scale;
                }
                sum += w * std::sqrt(d2);
            }
            worst = std::max(worst, sum - m);
            ASSERT_LE(sum, m + mu + 1e-12) << "dz " << dz << " at (" << f[0] << ", " << f[1] << ", " << f[2] << ")";
        }
        std::printf("dz %g: largest excess over m %.3g texel, margin %.3g\n", dz, worst, mu);
        EXPECT_GT(worst, 0) << "dz " << dz;
        EXPECT_LE(worst, mu);
    }
}

// Rays on the borders of the cone bins and of the cone itself, where the shader's float angles could
// fall on either side (RELIEF_ANGLE_GUARD): next to a border between bins the cones variant steps the
// refined map, next to the cone's border every variant steps the Donnelly map; away from the borders
// the grids are ReliefTracer's. A volume whose grids hold different constants tells from one step
// which grid a ray took.
/// A flat 4 x 4 x 2 volume (the surface at the floor) whose grids hold constants that tell from one
/// step which grid a ray took: donnelly 10, refined 2, cone b 3 + b / 4, binned as `binning`.
Volume constant_grid_volume(const ConeBinning& binning) {
    Volume volume;
    volume.shape = {4, 4, 2, 4.0};
    const std::size_t voxels = volume.shape.voxel_count();
    Parameters refined = {{kParamMaxAngleDeg, degrees(binning.max_angle)},
                          {kParamConeBands, std::int64_t(binning.bands)},
                          {kParamConeSectors, std::int64_t(binning.sectors)}};
    if (binning.spacing != BandSpacing::Equal) refined[kParamConeBandSpacing] = std::string(to_string(binning.spacing));
    volume.grids.push_back({kDonnellyGrid, {}, std::vector<float>(voxels, 10.0f)});
    volume.grids.push_back({kRefinedGrid, refined, std::vector<float>(voxels, 2.0f)});
    for (int bin = 0; bin < binning.count(); ++bin)
        volume.grids.push_back({cone_grid_name(bin), {}, std::vector<float>(voxels, 3.0f + 0.25f * float(bin))});
    volume.surface_depth.assign(16, 4.0f);  // flat, at the floor
    return volume;
}

TEST(GpuTracer, RaysOnTheBordersOfTheConeBinsStepAMapSafeOnBothSides) {
    const ConeBinning binning{.max_angle = radians(80), .bands = 2, .sectors = 4};
    const Volume volume = constant_grid_volume(binning);
    const double m = volume.shape.half_voxel_diagonal();
    const HeightField field(4, 4, volume.surface_depth, WrapMode::Repeat);
    const ReliefTracer cpu(volume, field);
    GpuTracer gpu(volume);
    // One fixed step: t is the chosen grid's constant (minus m for the Donnelly map).
    TraceOptions o;
    o.mode = TraceMode::FixedSteps;
    o.fixed_steps = 1;
    auto trace_one = [&](auto& tracer, const std::vector<Direction>& dirs, TraceVariant v) {
        o.variant = v;
        const std::vector<std::pair<double, double>> entries(dirs.size(), {1.5, 2.5});
        std::vector<TraceHit> hits(dirs.size());
        tracer.trace_batch(entries, dirs, o, hits);
        return hits;
    };
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    auto as_float = [](const Direction& d) { return Direction{double(float(d.x)), double(float(d.y)), double(float(d.z))}; };
    std::vector<Direction> bin_borders, cone_border, inner;
    for (int n = 0; n < 4000; ++n) {
        const double jitter = (u(rng) - 0.5) * 2e-7;  // float rounding's size, either side
        const double theta = 0.05 + u(rng) * (binning.max_angle - 0.1), phi = u(rng) * 2 * std::numbers::pi;
        bin_borders.push_back(as_float(direction_from_angles(binning.max_angle / 2 + jitter, phi)));  // between the bands
        bin_borders.push_back(as_float(direction_from_angles(theta, int(u(rng) * 4) * std::numbers::pi / 2 + jitter)));  // sectors
        cone_border.push_back(as_float(direction_from_angles(binning.max_angle + jitter, phi)));
        // Well inside a bin: at least 1e-3 rad from its borders.
        const int band = n % 2, sector = (n / 2) % 4;
        inner.push_back(as_float(direction_from_angles(binning.max_angle * (band + 0.01 + 0.98 * u(rng)) / 2,
                                                       std::numbers::pi / 2 * (sector + 0.01 + 0.98 * u(rng)))));
    }
    std::size_t cpu_took_a_cone_map = 0;
    const std::vector<TraceHit> gpu_bins = trace_one(gpu, bin_borders, TraceVariant::Cones),
                                cpu_bins = trace_one(cpu, bin_borders, TraceVariant::Cones);
    for (std::size_t i = 0; i < gpu_bins.size(); ++i) {
        ASSERT_FLOAT_EQ(gpu_bins[i].t, 2.0) << "ray " << i << " next to a border between bins steps the refined map";
        cpu_took_a_cone_map += cpu_bins[i].t >= 3;
    }
    EXPECT_GT(cpu_took_a_cone_map, bin_borders.size() / 2);  // the C++ tracer, in doubles, picks a bin
    for (TraceVariant v : {TraceVariant::Refined, TraceVariant::Cones}) {
        const std::vector<TraceHit> hits = trace_one(gpu, cone_border, v);
        for (std::size_t i = 0; i < hits.size(); ++i)
            ASSERT_FLOAT_EQ(hits[i].t, 10.0 - m) << to_string(v) << " ray " << i << " next to the cone's border";
    }
    const std::vector<TraceHit> gpu_inner = trace_one(gpu, inner, TraceVariant::Cones), cpu_inner = trace_one(cpu, inner, TraceVariant::Cones);
    for (std::size_t i = 0; i < inner.size(); ++i) ASSERT_FLOAT_EQ(gpu_inner[i].t, cpu_inner[i].t) << "ray " << i << " inside a bin";
}

TEST(GpuTracer, GrazingSpacedBandsPickTheBinTheCppTracerPicks) {
    const ConeBinning binning{.max_angle = radians(80), .bands = 3, .sectors = 2, .spacing = BandSpacing::Grazing};
    const Volume volume = constant_grid_volume(binning);
    const HeightField field(4, 4, volume.surface_depth, WrapMode::Repeat);
    const ReliefTracer cpu(volume, field);
    GpuTracer gpu(volume);
    TraceOptions o;
    o.mode = TraceMode::FixedSteps;
    o.fixed_steps = 1;
    o.variant = TraceVariant::Cones;
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(0, 1);
    auto as_float = [](const Direction& d) { return Direction{double(float(d.x)), double(float(d.y)), double(float(d.z))}; };
    // Inside a band (at least 1e-3 rad from its edges, which are not equal angles), and on its inner edges.
    std::vector<Direction> inner, edges;
    for (int n = 0; n < 3000; ++n) {
        const int band = n % 3;
        const double t0 = binning.band_edge(band) + 1e-3, t1 = binning.band_edge(band + 1) - 1e-3;
        const double phi = std::numbers::pi * (int(u(rng) * 2) + 0.01 + 0.98 * u(rng));
        inner.push_back(as_float(direction_from_angles(t0 + u(rng) * (t1 - t0), phi)));
        edges.push_back(as_float(direction_from_angles(binning.band_edge(1 + n % 2) + (u(rng) - 0.5) * 2e-7, phi)));
    }
    auto trace = [&](auto& tracer, const std::vector<Direction>& dirs) {
        const std::vector<std::pair<double, double>> entries(dirs.size(), {1.5, 2.5});
        std::vector<TraceHit> hits(dirs.size());
        tracer.trace_batch(entries, dirs, o, hits);
        return hits;
    };
    const std::vector<TraceHit> gpu_inner = trace(gpu, inner), cpu_inner = trace(cpu, inner);
    for (std::size_t i = 0; i < inner.size(); ++i) {
        ASSERT_FLOAT_EQ(cpu_inner[i].t, 3.0 + 0.25 * binning.bin_of(inner[i])) << "ray " << i;
        ASSERT_FLOAT_EQ(gpu_inner[i].t, cpu_inner[i].t) << "ray " << i << " inside a bin";
    }
    const std::vector<TraceHit> gpu_edges = trace(gpu, edges);
    for (std::size_t i = 0; i < edges.size(); ++i)
        ASSERT_FLOAT_EQ(gpu_edges[i].t, 2.0) << "ray " << i << " next to a grazing band edge steps the refined map";
}

// The emulation is not the exact lookup: rounded weights and the margin change the steps of some
// rays (otherwise the test above would check nothing beyond the manual mode).
TEST(GpuTracer, EmulatedEightBitWeightsChangeTheStepsOfSomeRays) {
    const GpuScene& g = scenes()[1];  // rocks
    GpuTracer manual(g.scene->volume), emulated(g.scene->volume, gl::GpuTracerOptions{.filter = TrilinearFilter::Emulated8Bit});
    std::vector<TraceHit> a(kRays), b(kRays);
    manual.trace_batch(g.entries, g.dirs, {}, a);
    emulated.trace_batch(g.entries, g.dirs, {}, b);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < kRays; ++i) differ += a[i].stop_t != b[i].stop_t;
    EXPECT_GT(differ, kRays / 100);
}

TEST(GpuTracer, FixedStepsStopWhereTheCppTracerStops) {
    for (const GpuScene& g : scenes()) {
        SCOPED_TRACE(g.scene->name);
        GpuTracer gpu(g.scene->volume);
        for (TraceVariant v : kVariants) {
            SCOPED_TRACE(to_string(v));
            TraceOptions o;
            o.variant = v;
            o.mode = TraceMode::FixedSteps;
            o.fixed_steps = 16;  // Donnelly's shader
            std::vector<TraceHit> cpu(kRays), ours(kRays);
            g.cpu->trace_batch(g.entries, g.dirs, o, cpu);
            gpu.trace_batch(g.entries, g.dirs, o, ours);
            std::size_t same_steps = 0, far = 0, past = 0;
            for (std::size_t i = 0; i < kRays; ++i) {
                ASSERT_FALSE(ours[i].converged);
                same_steps += ours[i].steps == cpu[i].steps;
                far += distance(ours[i], cpu[i]) > kHitTolerance;
                past += ours[i].t > g.exact[i] + kStopTolerance;
            }
            EXPECT_GE(double(same_steps), 0.99 * kRays);
            EXPECT_EQ(far, 0u);
            EXPECT_EQ(past, 0u);
        }
    }
}

// The atlas entry reads the same texels through texelFetch and blends them in the same order: the
// results equal the 3D texture's bit for bit.
TEST(GpuTracer, TheFlipbookAtlasGivesTheSameTracesAsTheThreeDimensionalTexture) {
    for (const GpuScene& g : scenes()) {
        SCOPED_TRACE(g.scene->name);
        GpuTracer volume(g.scene->volume), atlas(g.scene->volume, gl::GpuTracerOptions{.texture = gl::VolumeTexture::Atlas});
        for (TraceVariant v : kVariants) {
            TraceOptions o;
            o.variant = v;
            std::vector<TraceHit> a(kRays), b(kRays);
            volume.trace_batch(g.entries, g.dirs, o, a);
            atlas.trace_batch(g.entries, g.dirs, o, b);
            for (std::size_t i = 0; i < kRays; ++i) {
                ASSERT_EQ(a[i].t, b[i].t) << to_string(v) << " ray " << i;
                ASSERT_EQ(a[i].stop_t, b[i].stop_t);
                ASSERT_EQ(a[i].steps, b[i].steps);
                ASSERT_EQ(a[i].fetches, b[i].fetches);
            }
        }
    }
}

// From the surface points the rays hit, toward viewers anywhere in the 80-degree cone: the shader's
// visible() answers as ReliefTracer::visible. The shader lifts the start by 1e-5 R, the C++ tracer
// by 1e-7 R (below a float's rounding of the surface); rays whose answer that difference decides
// (the double-precision walk from the shader's start answers as the shader) are set aside, and must
// be rare; of the rest, at most 1 in 10^4 may differ (a float walk grazing an edge; none here).
TEST(GpuTracer, VisibilityAgreesWithTheCppTracer) {
    std::size_t hidden = 0, seen = 0;
    for (const GpuScene& g : scenes()) {
        SCOPED_TRACE(g.scene->name);
        GpuTracer gpu(g.scene->volume);
        std::vector<TraceHit> hits(kRays);
        g.cpu->trace_batch(g.entries, g.dirs, {}, hits);
        std::mt19937 rng(17);
        std::vector<std::array<double, 3>> points(kRays);
        std::vector<Direction> up(kRays);
        // The C++ tracer asks at the point of the surface at the float-rounded x, y (in double, on the
        // surface: its 1e-7 R lift needs that); the shader gets that depth rounded to float.
        std::vector<std::array<double, 3>> gpu_points(kRays);
        for (std::size_t i = 0; i < kRays; ++i) {
            const double x = double(float(hits[i].x)), y = double(float(hits[i].y));
            points[i] = {x, y, g.scene->field->depth_at_texel(x, y)};
            gpu_points[i] = {x, y, double(float(points[i][2]))};
            Direction d = sample_cone_direction(radians(80), rng);
            up[i] = {double(float(d.x)), double(float(d.y)), -double(float(d.z))};
        }
        std::vector<std::uint8_t> ours(kRays);
        gpu.visible_batch(gpu_points, up, ours);
        const double R = g.scene->volume.shape.depth_texels;
        std::size_t differ = 0, lift_decided = 0;
        for (std::size_t i = 0; i < kRays; ++i) {
            const auto [x, y, z] = points[i];
            const bool cpu = g.cpu->visible(x, y, z, up[i]);
            if (bool(ours[i]) == cpu) {
                (cpu ? seen : hidden) += 1;
            } else if (bool(ours[i]) == std::isinf(first_surface_hit(*g.scene->field, R, Ray{x, y, z - 1e-5 * R, up[i]}))) {
                ++lift_decided;
            } else {
                ++differ;
            }
        }
        EXPECT_LE(differ, kRays / 10000);
        EXPECT_LE(lift_decided, kRays / 1000);
        std::printf("%s: visibility decided by the lift on %zu rays, differs on %zu\n", g.scene->name.c_str(), lift_decided, differ);
    }
    std::printf("hidden %zu, seen %zu\n", hidden, seen);
    EXPECT_GT(hidden, kRays / 10);  // the maps do hide points: the check is not vacuous
    EXPECT_GT(seen, kRays / 10);
}

// The adversarial test maps (spikes, one-texel walls, slots, seams, constants, 1 x N, checkers) and
// random ones (one clamped), as test_tracer bakes them: the manual lookups agree with the C++
// tracer there too. Rays enter up to three tiles away (the wrap and clamp index paths), and some
// are no view rays (upward, level, NaN, beyond 2^24 texels, not unit): no hit on either side.
TEST(GpuTracer, ManualTrilinearAgreesOnTheAdversarialMapsAndRefusesWhatIsNoViewRay) {
    RefinedOptions refined;
    refined.binning.bands = 2;
    refined.binning.sectors = 4;
    refined.directions = 48;
    std::mt19937 rng(29);
    std::uniform_real_distribution<double> u(0, 1);
    for (const auto& [map, wrap] : test::tracer_maps()) {
        SCOPED_TRACE(map.name);
        test::Scene s(map, wrap, 5, {.slices = 6, .refined = refined, .max_ray_angle = radians(88)});
        s.volume.surface_depth = s.field->depths();
        const ReliefTracer cpu(s.volume, *s.field);
        GpuTracer gpu(s.volume);
        const std::size_t n = 20000;
        std::vector<std::pair<double, double>> entries(n);
        std::vector<Direction> dirs(n);
        for (std::size_t i = 0; i < n; ++i) {
            const Direction d = sample_cone_direction(radians(i % 10 == 0 ? 88 : 80), rng);
            dirs[i] = {double(float(d.x)), double(float(d.y)), double(float(d.z))};
            entries[i] = {double(float((7 * u(rng) - 3) * map.width)), double(float((7 * u(rng) - 3) * map.height))};
            if (i % 100 == 1) dirs[i].z = -dirs[i].z;  // upward
            if (i % 100 == 2) dirs[i] = {0.6, 0.8, 0.0};  // level
            if (i % 100 == 3) entries[i].first = std::numeric_limits<double>::quiet_NaN();
            if (i % 100 == 4) entries[i].second = 1e30;
            if (i % 100 == 5) dirs[i].y = 1e20;  // finite, not a unit direction
        }
        auto no_view_ray = [](std::size_t i) { return i % 100 >= 1 && i % 100 <= 5; };
        for (TraceVariant v : kVariants) {
            SCOPED_TRACE(to_string(v));
            TraceOptions o;
            o.variant = v;
            std::vector<TraceHit> a(n), b(n);
            cpu.trace_batch(entries, dirs, o, a);
            gpu.trace_batch(entries, dirs, o, b);
            std::size_t same_steps = 0, far = 0, past = 0, rays = 0;
            for (std::size_t i = 0; i < n; ++i) {
                if (no_view_ray(i)) {
                    ASSERT_FALSE(a[i].hit);
                    ASSERT_FALSE(b[i].hit) << "ray " << i;
                    continue;
                }
                ++rays;
                ASSERT_TRUE(b[i].converged) << "ray " << i;
                same_steps += a[i].steps == b[i].steps;
                far += distance(a[i], b[i]) > kHitTolerance;
                past += b[i].stop_t > s.exact(entries[i].first, entries[i].second, dirs[i]) + kStopTolerance;
            }
            EXPECT_GE(double(same_steps), 0.99 * double(rays));
            EXPECT_EQ(far, 0u);
            EXPECT_EQ(past, 0u);
        }
    }
}

// The shader reads grids trilinearly: a volume whose refined and cone grids are baked for nearest
// lookups is refused with one line, not stepped by lookups it is not safe for.
TEST(GpuTracer, RefusesGridsBakedForNearestLookups) {
    RefinedOptions nearest;
    nearest.binning.bands = 1;
    nearest.binning.sectors = 2;
    nearest.directions = 16;
    nearest.lookup = Lookup::Nearest;
    const test::Scene s(test::random_map(8, 8, 3), WrapMode::Repeat, 3, {.slices = 4, .refined = nearest});
    ASSERT_EQ(ReliefTracer(s.volume, *s.field).refined_lookup(), Lookup::Nearest);
    try {
        GpuTracer gpu(s.volume);
        FAIL() << "the GLSL tracer took nearest grids";
    } catch (const std::invalid_argument& e) {
        const std::string message = e.what();
        EXPECT_EQ(message.find('\n'), std::string::npos);
        EXPECT_NE(message.find("nearest"), std::string::npos) << message;
    }
}

// Run by ctest with no EGL vendor (gpu.no_context): the constructor fails with one clear line.
TEST(GpuTracerWithoutGl, DISABLED_FailsWithOneLineWhenNoContextCanBeMade) {
    const GpuScene& g = scenes().front();
    try {
        GpuTracer gpu(g.scene->volume);
        FAIL() << "a GL context was made: " << gpu.renderer();
    } catch (const Error& e) {
        const std::string message = e.what();
        EXPECT_EQ(message.find('\n'), std::string::npos);
        EXPECT_EQ(message.rfind("no OpenGL 4.3 context: ", 0), 0u) << message;
    }
}

}  // namespace
}  // namespace reliefdf
