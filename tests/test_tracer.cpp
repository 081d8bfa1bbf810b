// The runtime tracer: its exact final approach against the CGAL ray caster, and whole traces through
// baked Donnelly, refined and cone maps (exact hits, never past the surface), plus visibility.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "reliefdf/reference/exact_ray.h"
#include "reliefdf/bake/refined_distance.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/height_pyramid.h"
#include "reliefdf/runtime/surface_hit.h"
#include "reliefdf/runtime/tile_camera.h"
#include "../runtime/src/ray_lanes.h"
#include "test_support.h"

namespace reliefdf {
namespace {

using test::Scene;

/// The refined bake of the tracer tests: 2 bands x 4 sectors of cone maps over the default 80 degrees.
RefinedOptions refined_options(Lookup lookup = Lookup::Trilinear) {
    RefinedOptions o;
    o.binning.bands = 2;
    o.binning.sectors = 4;
    o.directions = 48;
    o.lookup = lookup;
    return o;
}

TEST(SurfaceHit, AgreesWithTheCgalRayCaster) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    for (const auto& [map, wrap] : test::tracer_maps()) {
        SCOPED_TRACE(map.name);
        const Scene s(map, wrap, 4);  // no volume: the field and the caster only
        const HeightPyramid pyramid(*s.field);
        const double R = s.depth;
        for (int n = 0; n < 400; ++n) {
            const double x = texel_to_lattice(u(rng) * map.width), y = texel_to_lattice(u(rng) * map.height);
            const double z = u(rng) * s.field->depth_at_lattice(x, y);
            Direction d = sample_cone_direction(radians(85), rng);
            if (n % 4 == 0) d.z = -d.z;  // upward, as visibility queries go
            const double exact = s.caster->first_hit_lattice(x, y, z, d);
            const double ours = first_surface_hit_lattice(*s.field, R, x, y, z, d, 1e9);
            const double skipping = first_surface_hit_lattice(*s.field, R, x, y, z, d, 1e9, nullptr, &pyramid);
            if (std::isinf(exact)) {
                EXPECT_TRUE(std::isinf(ours)) << "ours " << ours;
                EXPECT_TRUE(std::isinf(skipping)) << "with the pyramid " << skipping;
            } else {
                EXPECT_NEAR(ours, exact, 1e-6 * (1 + exact)) << "from (" << x << ", " << y << ", " << z << ")";
                EXPECT_NEAR(skipping, exact, 1e-6 * (1 + exact)) << "with the pyramid, from (" << x << ", " << y << ", " << z << ")";
            }
        }
    }
}

// The least depth of every block equals the least of the samples its cells touch, found by brute
// force, on fields whose sizes are no powers of two, thin ones, and both wraps.
TEST(HeightPyramid, EveryBlockHoldsTheHighestSampleItsCellsTouch) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> depth(0.0f, 5.0f);
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{13, 7}, {1, 9}, {16, 16}, {5, 1}, {2, 2}, {33, 3}})
        for (const WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
            SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + " " + std::string(to_string(wrap)));
            std::vector<float> samples(std::size_t(w) * std::size_t(h));
            for (float& v : samples) v = depth(rng);
            const HeightField field(w, h, samples, wrap);
            const HeightPyramid pyramid(field);
            const int cx = wrap == WrapMode::Repeat ? w : w - 1, cy = wrap == WrapMode::Repeat ? h : h - 1;
            if (cx < 1 || cy < 1) {
                EXPECT_EQ(pyramid.levels(), 0);
                continue;
            }
            ASSERT_EQ(pyramid.cells_x(), cx);
            ASSERT_EQ(pyramid.cells_y(), cy);
            ASSERT_GE(pyramid.levels(), 1);
            EXPECT_EQ(pyramid.blocks_x(pyramid.levels() - 1), 1);
            EXPECT_EQ(pyramid.blocks_y(pyramid.levels() - 1), 1);
            for (int l = 0; l < pyramid.levels(); ++l)
                for (int bj = 0; bj < pyramid.blocks_y(l); ++bj)
                    for (int bi = 0; bi < pyramid.blocks_x(l); ++bi) {
                        float least = std::numeric_limits<float>::infinity();
                        for (int j = bj << l; j < std::min((bj + 1) << l, cy); ++j)
                            for (int i = bi << l; i < std::min((bi + 1) << l, cx); ++i)
                                for (int c = 0; c < 4; ++c) least = std::min(least, field.sample(i + c % 2, j + c / 2));
                        ASSERT_EQ(pyramid.min_depth(l, bi, bj), least) << "level " << l << " block " << bi << "," << bj;
                    }
        }
}

// Long walks (level and grazing rays over several tiles, upward rays to the top plane) find the same
// first hit with and without the pyramid.
TEST(SurfaceHit, ThePyramidWalkFindsTheCellWalksHitOnLongWalks) {
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> u(0, 1);
    int shortened = 0;  // walks the pyramid took in fewer fetches: blocks were skipped
    for (const auto& [map, wrap] : test::tracer_maps()) {
        SCOPED_TRACE(map.name);
        const Scene s(map, wrap, 4);
        const HeightPyramid pyramid(*s.field);
        for (int n = 0; n < 2000; ++n) {
            const double x = (6 * u(rng) - 3) * map.width, y = (6 * u(rng) - 3) * map.height;
            // Downward rays start above the highest sample now and then: those cross whole blocks.
            const double top = n % 4 == 1 ? double(s.field->min_depth()) : s.field->depth_at_lattice(x, y);
            const double z = u(rng) * top;
            Direction d = sample_cone_direction(radians(n % 3 == 0 ? 89.5 : 88), rng);
            if (n % 2 == 0) d.z = -d.z;
            int cells = 0, fetches = 0;
            const double flat = first_surface_hit_lattice(*s.field, s.depth, x, y, z, d, 1e9, &cells);
            const double skipping = first_surface_hit_lattice(*s.field, s.depth, x, y, z, d, 1e9, &fetches, &pyramid);
            if (std::isinf(flat)) {
                ASSERT_TRUE(std::isinf(skipping)) << "ray " << n;
            } else {
                ASSERT_NEAR(skipping, flat, 1e-9 * (1 + flat)) << "ray " << n;
            }
            shortened += fetches < cells;
        }
    }
    EXPECT_GT(shortened, 100) << "the pyramid hardly ever skipped a block";
}

// With refined and cone grids baked for trilinear and for nearest-voxel lookups, along the same rays.
TEST(ReliefTracer, EveryVariantFindsTheExactHitAndNeverStepsPastIt) {
    std::uniform_real_distribution<double> u(0, 1);
    for (const Lookup lookup : {Lookup::Trilinear, Lookup::Nearest}) {
        std::mt19937 rng(5);
        for (const auto& [map, wrap] : test::tracer_maps()) {
            SCOPED_TRACE(map.name + " " + std::string(to_string(lookup)));
            const Scene s(map, wrap, 5, {.slices = 6, .refined = refined_options(lookup)});
            const ReliefTracer tracer(s.volume, *s.field);
            ASSERT_EQ(tracer.refined_lookup(), lookup);
            ASSERT_NE(tracer.binning(), nullptr);
            const double tol = 1e-4 * s.volume.shape.depth_texels;
            for (int n = 0; n < 300; ++n) {
                // Beyond the baked 80 degrees now and then: those rays fall back to the Donnelly map.
                const Direction d = sample_cone_direction(radians(n % 10 == 0 ? 88 : 80), rng);
                const double x = u(rng) * map.width, y = u(rng) * map.height;
                const double exact = s.caster->first_hit(Ray{x, y, 0, d});
                ASSERT_TRUE(std::isfinite(exact));
                for (TraceVariant v : {TraceVariant::Donnelly, TraceVariant::Refined, TraceVariant::Cones})
                    for (const double handoff : {0.0, TraceOptions{}.handoff_cells, 4.0}) {
                        TraceOptions o;
                        o.variant = v;
                        o.handoff_cells = handoff;
                        o.walk = handoff > 1 ? ExactWalk::Pyramid : ExactWalk::Cells;
                        const TraceHit h = tracer.trace(x, y, d, o);
                        ASSERT_TRUE(h.converged) << to_string(v) << " handoff " << handoff;
                        EXPECT_NEAR(h.t, exact, 1e-6 * (1 + exact)) << to_string(v) << " handoff " << handoff;
                        EXPECT_LE(h.stop_t, exact + tol) << to_string(v) << " handoff " << handoff << " stopped past the surface";
                        EXPECT_LE(h.steps, o.max_steps);
                        // The stepping alone (many fixed steps, no exact finish) must stay in front of the hit.
                        o.mode = TraceMode::FixedSteps;
                        o.fixed_steps = 64;
                        const TraceHit f = tracer.trace(x, y, d, o);
                        EXPECT_LE(f.t, exact + tol) << to_string(v) << " stepped past the surface";
                    }
            }
        }
    }
}

TEST(ReliefTracer, UnsafeVariantsEndInTheExactFinishAndFindTheExactHitWhenTheyStopShortOfIt) {
    std::mt19937 rng(8);
    std::uniform_real_distribution<double> u(0, 1);
    long stopped_past = 0, rays = 0;
    for (const auto& [map, wrap] : test::tracer_maps()) {
        SCOPED_TRACE(map.name);
        const Scene s(map, wrap, 5, {.slices = 6, .unsafe = {.donnelly_unsafe = true, .refined_unsafe = true}});
        const ReliefTracer tracer(s.volume, *s.field);
        for (int n = 0; n < 300; ++n) {
            const Direction d = sample_cone_direction(radians(80), rng);
            const double x = u(rng) * map.width, y = u(rng) * map.height;
            const double exact = s.caster->first_hit(Ray{x, y, 0, d});
            for (TraceVariant v : {TraceVariant::DonnellyUnsafe, TraceVariant::RefinedUnsafe})
                for (const double handoff : {0.0, 1.0}) {
                    TraceOptions o;
                    o.variant = v;
                    o.handoff_cells = handoff;
                    const TraceHit h = tracer.trace(x, y, d, o);
                    ASSERT_TRUE(h.converged);
                    ++rays;
                    if (h.stop_t <= exact) {
                        EXPECT_NEAR(h.t, exact, 1e-6 * (1 + exact)) << to_string(v) << " stopped short of the hit";
                    } else {
                        ++stopped_past;
                        // Past the first hit: its stop point if that is in the solid, else a later crossing.
                        EXPECT_GE(h.t, h.stop_t - 1e-9) << to_string(v);
                        const double below = h.z - s.field->depth_at_texel(h.x, h.y);
                        EXPECT_TRUE(h.t == h.stop_t ? below >= -1e-6 : std::abs(below) <= 1e-6 * (1 + h.z)) << to_string(v);
                    }
                }
        }
    }
    std::cout << stopped_past << " of " << rays << " unsafe traces stopped past the first hit\n";
}

// The batch kernels (interleaved scalar, and AVX2 where the CPU has it) must take exactly the steps
// trace() takes: same t, same counts, same hits, bit for bit. Rays include entries several tiles
// away (wrap and clamp paths of the index arithmetic), beyond the baked cone, level and upward ones,
// grazing ones (d.z of 1e-8, 1e-12 and 1e-300, which end at the travel bound, also a small one), and
// more rays than one chunk and one set of lanes; refined and cone grids for both lookups (the
// nearest ones step in the scalar kernel).
TEST(ReliefTracer, BatchTracesMatchSingleRayTraces) {
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> u(0, 1);
    for (const Lookup lookup : {Lookup::Trilinear, Lookup::Nearest})
        for (const auto& [map, wrap] : test::tracer_maps()) {
            SCOPED_TRACE(map.name + " " + std::string(to_string(lookup)));
            const Scene s(map, wrap, 5,
                          {.slices = 6, .refined = refined_options(lookup), .unsafe = {.donnelly_unsafe = true, .refined_unsafe = true}});
            const ReliefTracer tracer(s.volume, *s.field);
            const std::size_t n = 700;
            std::vector<std::pair<double, double>> entries(n);
            std::vector<Direction> dirs(n);
            for (std::size_t i = 0; i < n; ++i) {
                entries[i] = {(7 * u(rng) - 3) * map.width, (7 * u(rng) - 3) * map.height};
                dirs[i] = sample_cone_direction(radians(i % 7 == 0 ? 89 : 80), rng);
                if (i % 50 == 1) dirs[i].z = -dirs[i].z;     // upward: not a view ray
                if (i % 50 == 2) dirs[i] = {0.6, 0.8, 0.0};  // level
                if (i % 50 == 3) entries[i].first = std::numeric_limits<double>::quiet_NaN();
                if (i % 50 == 4) entries[i].second = 1e300;
                if (i % 50 == 5) dirs[i].x = std::numeric_limits<double>::infinity();
                if (i % 50 == 6) dirs[i].y = 1e200;  // finite, but not a unit direction
                if (i % 50 >= 7 && i % 50 <= 9) {    // grazing: the walk ends at the bound or a hit
                    const double dz = std::array{1e-8, 1e-12, 1e-300}[i % 50 - 7], phi = 2 * std::numbers::pi * u(rng);
                    dirs[i] = {std::cos(phi), std::sin(phi), dz};
                }
            }
            auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
            for (TraceVariant v : {TraceVariant::Donnelly, TraceVariant::Refined, TraceVariant::Cones, TraceVariant::DonnellyUnsafe,
                                   TraceVariant::RefinedUnsafe})
                for (int mode = 0; mode < 7; ++mode) {
                    TraceOptions o;
                    o.variant = v;
                    if (mode == 1) o.mode = TraceMode::FixedSteps;
                    if (mode == 2) o.mode = TraceMode::FixedSteps, o.fixed_steps = 0;
                    if (mode == 3) o.max_steps = 3, o.epsilon = 0.2;
                    if (mode == 4) o.handoff_cells = 0;  // epsilon alone
                    if (mode == 5) o.handoff_cells = 3.5;
                    if (mode == 6) o.max_travel_depths = 0.5, o.walk = ExactWalk::Pyramid;  // many rays give up
                    std::vector<TraceHit> batch(n);
                    tracer.trace_batch(entries, dirs, o, batch);
                    for (std::size_t i = 0; i < n; ++i) {
                        const TraceHit h = tracer.trace(entries[i].first, entries[i].second, dirs[i], o);
                        ASSERT_EQ(batch[i].t, h.t) << to_string(v) << " mode " << mode << " ray " << i;
                        ASSERT_EQ(batch[i].stop_t, h.stop_t);
                        ASSERT_EQ(batch[i].steps, h.steps);
                        ASSERT_EQ(batch[i].fetches, h.fetches);
                        ASSERT_EQ(batch[i].converged, h.converged);
                        ASSERT_EQ(batch[i].hit, h.hit);
                        ASSERT_EQ(batch[i].bound, h.bound);
                        ASSERT_TRUE(same(batch[i].x, h.x));
                        ASSERT_TRUE(same(batch[i].z, h.z));
                        if (i % 50 >= 1 && i % 50 <= 6) {
                            ASSERT_FALSE(h.hit) << "ray " << i << " is no view ray";
                        }
                    }
                }
            // Both kernels directly, whichever trace_batch picks on this CPU.
            const VolumeSampler grid(s.volume.shape, wrap, s.volume.find("donnelly")->values.data());
            const VolumeSampler other(s.volume.shape, wrap, s.volume.find("refined")->values.data(), lookup);
            std::vector<detail::LaneRay> reference(n);
            for (std::size_t i = 0; i < n; ++i) {
                detail::LaneRay& r = reference[i];
                r.x = entries[i].first, r.y = entries[i].second, r.d = dirs[i];
                // Lanes on different grids; the kernels' precondition is the tracer's: finite rays going down.
                if (i % 50 < 1 || i % 50 > 6) r.grid = i % 3 == 0 ? &other : &grid;
                r.offset = i % 3 == 0 ? 0.0 : 0.7;
                r.stop = std::array{0.05, 0.3, 2.0, 1e7}[i % 4];  // each lane its own hand-off value
            }
            detail::LaneOptions lo;
            lo.depth_texels = s.volume.shape.depth_texels;
            auto interleaved = reference, avx2 = reference;
            for (auto& r : reference)
                while (detail::step_ray(r, lo)) {
                }
            detail::step_rays_interleaved(interleaved.data(), n, lo);
            const bool have_avx2 = detail::avx2_lanes_available(s.volume.shape) && lookup == Lookup::Trilinear;
            if (have_avx2) detail::step_rays_avx2(avx2.data(), n, lo);
            for (std::size_t i = 0; i < n; ++i) {
                ASSERT_EQ(interleaved[i].t, reference[i].t) << "ray " << i;
                ASSERT_EQ(interleaved[i].steps, reference[i].steps);
                if (!have_avx2) continue;
                ASSERT_EQ(avx2[i].t, reference[i].t) << "ray " << i;
                ASSERT_EQ(avx2[i].steps, reference[i].steps);
            }
        }
}

/// A constant map: its surface is flat at half the depth (and so is a clamp tile's extension), so a
/// grazing view ray has no hit for about R / (2 d.z) along it, and nothing hides a point from above.
test::TestMap flat_map(int width, int height) {
    return test::make_map("flat", width, height, [](int, int) { return 0.5; });
}

/// The unit direction at azimuth phi whose z component is exactly `dz` (> 0 down, < 0 up; d.z of
/// 1e-300 has no angle that rounds to it).
Direction grazing(double phi, double dz) {
    const double horizontal = std::sqrt(1 - dz * dz);
    return {horizontal * std::cos(phi), horizontal * std::sin(phi), dz};
}

/// The most fetches a converge-mode trace with the cell walk takes (relief_tracer.h,
/// TraceOptions::max_travel_depths): its steps, and the cells of a walk over max_travel_depths · R of
/// horizontal travel.
double work_bound(const TraceOptions& o, double R) { return o.max_steps + std::sqrt(2.0) * o.max_travel_depths * R + 3; }

// Rays at a grazing angle (d.z of 1e-3, 1e-8, 1e-12 and 1e-300), level (d.z = 0) and slightly upward,
// on repeat and clamp tiles, through trace, trace_batch and trajectory: every one ends within the
// documented work (TraceOptions::max_travel_depths) with the documented result. Over the flat map a
// ray hits the surface R / 2 down where that lies within the bound (d.z = 1e-3: 500 R away) and gives
// up at the bound otherwise; over the random maps rays hit (exactly on the surface, within the bound)
// or give up there. Level and upward rays are no view rays.
TEST(ReliefTracer, GrazingLevelAndUpwardRaysEndWithinTheTravelBound) {
    std::mt19937 rng(41);
    std::uniform_real_distribution<double> u(0, 1);
    struct Case {
        test::TestMap map;
        WrapMode wrap;
    };
    std::vector<Case> cases;
    cases.push_back({flat_map(12, 10), WrapMode::Repeat});
    cases.push_back({flat_map(12, 10), WrapMode::Clamp});
    cases.push_back({test::random_map(12, 10, 4), WrapMode::Repeat});
    cases.push_back({test::random_map(9, 11, 8), WrapMode::Clamp});
    int bound = 0, hit = 0;
    for (const Case& c : cases) {
        const bool flat = c.map.name == "flat";
        SCOPED_TRACE(c.map.name + " " + std::string(to_string(c.wrap)));
        const Scene s(c.map, c.wrap, 5, {.slices = 6, .refined = refined_options(), .exact_caster = false});
        const ReliefTracer tracer(s.volume, *s.field);
        const double R = s.volume.shape.depth_texels;
        std::vector<std::pair<double, double>> entries;
        std::vector<Direction> dirs;
        for (const double dz : {1e-3, 1e-8, 1e-12, 1e-300, 0.0, -1e-12, -1e-3})
            for (int n = 0; n < 12; ++n) {
                // Axis-aligned azimuths too (along a row of cells), entries up to a tile away.
                const double phi = n < 4 ? n * std::numbers::pi / 2 : 2 * std::numbers::pi * u(rng);
                entries.emplace_back((3 * u(rng) - 1) * c.map.width, (3 * u(rng) - 1) * c.map.height);
                dirs.push_back(grazing(phi, dz));
            }
        for (const double max_travel : {TraceOptions{}.max_travel_depths, 3.0})
            for (const ExactWalk walk : {ExactWalk::Cells, ExactWalk::Pyramid}) {
                TraceOptions o;
                o.max_travel_depths = max_travel;
                o.walk = walk;
                std::vector<TraceHit> batch(entries.size());
                tracer.trace_batch(entries, dirs, o, batch);
                for (std::size_t i = 0; i < entries.size(); ++i) {
                    const auto [x, y] = entries[i];
                    const Direction& d = dirs[i];
                    const TraceHit h = tracer.trace(x, y, d, o);
                    SCOPED_TRACE("ray " + std::to_string(i) + ", d.z " + std::to_string(d.z) + ", max_travel " +
                                 std::to_string(max_travel) + ", walk " + std::string(to_string(walk)));
                    ASSERT_EQ(batch[i].t, h.t);
                    ASSERT_EQ(batch[i].fetches, h.fetches);
                    ASSERT_EQ(batch[i].hit, h.hit);
                    ASSERT_EQ(batch[i].bound, h.bound);
                    if (!(d.z > 0)) {  // level or upward: no view ray, refused at once
                        EXPECT_FALSE(h.hit);
                        EXPECT_FALSE(h.bound);
                        EXPECT_EQ(h.fetches, 0);
                        EXPECT_EQ(h.t, 0.0);
                        continue;
                    }
                    // The cell walk's cells; the pyramid adds block tests, at most one per level (4 here) per cell.
                    const double cells = walk == ExactWalk::Cells ? 1 : 6;
                    EXPECT_LE(h.fetches, o.max_steps + cells * (work_bound(o, R) - o.max_steps));
                    const double limit = travel_bound(d, R, max_travel);
                    EXPECT_NEAR(limit * std::hypot(d.x, d.y), max_travel * R, 1e-9 * max_travel * R);
                    if (h.hit) {
                        ++hit;
                        EXPECT_TRUE(h.converged);
                        EXPECT_FALSE(h.bound);
                        EXPECT_LE(h.t, limit);
                        EXPECT_NEAR(h.z, s.field->depth_at_texel(h.x, h.y), 1e-9 * R);
                    } else {
                        ++bound;
                        EXPECT_TRUE(h.bound);
                        EXPECT_FALSE(h.converged);
                        EXPECT_EQ(h.t, std::max(h.stop_t, limit));
                        EXPECT_EQ(h.x, x + h.t * d.x);
                        EXPECT_EQ(h.y, y + h.t * d.y);
                    }
                    if (flat) {
                        const double surface = R / 2 / d.z;  // where the ray meets the flat surface
                        if (surface <= limit) {
                            EXPECT_TRUE(h.hit);
                            EXPECT_NEAR(h.t, surface, 1e-9 * surface);
                        } else {
                            EXPECT_TRUE(h.bound);
                        }
                    }
                }
            }
        // trajectory() steps and never walks: t_after.size() fetches at most, whatever the angle; the
        // fixed-step traces it records, and nothing for a ray that is no view ray.
        for (std::size_t i = 0; i < entries.size(); i += 5) {
            std::vector<double> t(24);
            tracer.trajectory(entries[i].first, entries[i].second, dirs[i], TraceVariant::Refined, t);
            for (const int k : {1, 24}) {
                TraceOptions f;
                f.mode = TraceMode::FixedSteps;
                f.fixed_steps = k;
                const TraceHit h = tracer.trace(entries[i].first, entries[i].second, dirs[i], f);
                EXPECT_EQ(t[std::size_t(k - 1)], h.t) << "ray " << i;
                EXPECT_LE(h.steps, k);
                EXPECT_FALSE(h.bound) << "a fixed-step trace has no walk to give up";
                if (!(dirs[i].z > 0)) {
                    EXPECT_EQ(h.t, 0.0);
                }
            }
        }
    }
    EXPECT_GT(bound, 100);
    EXPECT_GT(hit, 10);  // the random maps do stop some grazing rays: the hit branch is not vacuous
}

// visible() ends within the travel bound too. From a point half way down a flat map nothing can hide
// it: a grazing way up that reaches the top plane within the bound is Visible, one that does not is
// Bound (visible() false: not proven), on repeat and clamp tiles, with both walks. On a random map a
// grazing way up is Hidden or Bound, one within reach Visible or Hidden. Level and downward directions
// are Visible at once, non-finite input Refused at once.
TEST(ReliefTracer, VisibilityEndsWithinTheTravelBound) {
    std::mt19937 rng(43);
    std::uniform_real_distribution<double> u(0, 1);
    for (const WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp})
        for (const bool flat : {true, false}) {
            const test::TestMap map = flat ? flat_map(12, 10) : test::random_map(12, 10, 4);
            SCOPED_TRACE(map.name + " " + std::string(to_string(wrap)));
            const Scene s(map, wrap, 5, {.slices = 4, .exact_caster = false});
            const ReliefTracer tracer(s.volume, *s.field);
            const double R = s.volume.shape.depth_texels;
            for (int n = 0; n < 40; ++n) {
                const double x = u(rng) * map.width, y = u(rng) * map.height, z = s.field->depth_at_texel(x, y);
                if (z < 1e-3 * R) continue;  // lifted above the top plane: visible whatever the bound
                const double phi = n < 4 ? n * std::numbers::pi / 2 : 2 * std::numbers::pi * u(rng);
                for (const ExactWalk walk : {ExactWalk::Pyramid, ExactWalk::Cells}) {
                    SCOPED_TRACE("point " + std::to_string(n) + ", walk " + std::string(to_string(walk)));
                    for (const double dz : {-1e-8, -1e-12, -1e-300}) {
                        const Visibility v = tracer.visibility(x, y, z, grazing(phi, dz), walk);
                        if (flat) {
                            EXPECT_EQ(v, Visibility::Bound) << "d.z " << dz;
                        }
                        EXPECT_NE(v, Visibility::Visible) << "d.z " << dz << ": the top plane lies beyond the bound";
                        EXPECT_FALSE(tracer.visible(x, y, z, grazing(phi, dz), walk));
                    }
                    // 1/1000 of a radian up, steeper than atan(1 / 1024): the top plane is within reach.
                    const Direction steep = grazing(phi, -1e-3);
                    ASSERT_LE(z / 1e-3, kDefaultMaxTravelDepths * R);
                    const Visibility v = tracer.visibility(x, y, z, steep, walk);
                    EXPECT_NE(v, Visibility::Bound);
                    if (flat) {
                        EXPECT_EQ(v, Visibility::Visible);
                    }
                    EXPECT_EQ(tracer.visible(x, y, z, steep, walk), v == Visibility::Visible);
                    // A bound half way up: what was visible is no longer proven so.
                    const Visibility half = tracer.visibility(x, y, z, steep, walk, 0.5 * z / 1e-3 / R);
                    if (v == Visibility::Visible) {
                        EXPECT_EQ(half, Visibility::Bound);
                    } else {
                        EXPECT_NE(half, Visibility::Visible);
                    }
                    // Level and downward: nothing above to be blocked on.
                    EXPECT_EQ(tracer.visibility(x, y, z, grazing(phi, 0.0), walk), Visibility::Visible);
                    EXPECT_EQ(tracer.visibility(x, y, z, grazing(phi, 1e-12), walk), Visibility::Visible);
                }
            }
            const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
            const Direction up = grazing(0.3, -1e-12);
            EXPECT_EQ(tracer.visibility(1, 1, nan, up), Visibility::Refused);
            EXPECT_EQ(tracer.visibility(nan, 1, 1, up), Visibility::Refused);
            EXPECT_EQ(tracer.visibility(1, 1, inf, up), Visibility::Refused);
            EXPECT_EQ(tracer.visibility(1, 1e300, 1, up), Visibility::Refused);
            EXPECT_EQ(tracer.visibility(1, 1, 1, {0.6, 0.8, nan}), Visibility::Refused);
            EXPECT_EQ(tracer.visibility(1, 1, 1, {2.0, 0.0, -0.5}), Visibility::Refused);
            EXPECT_FALSE(tracer.visible(1, 1, nan, up));
        }
}

TEST(ReliefTracer, RejectsNonFiniteOrMissizedGrids) {
    const auto map = test::random_map(6, 5, 2);
    Scene s(map, WrapMode::Repeat, 3, {.slices = 4});
    s.volume.grids[0].values[7] = std::numeric_limits<float>::infinity();
    EXPECT_THROW(ReliefTracer(s.volume, *s.field), std::invalid_argument);
    s.volume.grids[0].values[7] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(ReliefTracer(s.volume, *s.field), std::invalid_argument);
    s.volume.grids[0].values[7] = 1.0f;
    s.volume.grids[0].values.pop_back();  // one value short of width*height*slices
    EXPECT_THROW(ReliefTracer(s.volume, *s.field), std::invalid_argument);
}

// The cell rule of a nearest lookup, written out: voxel (i, j, k) owns texels x in [i, i+1),
// y in [j, j+1) and depths z in [k dz, (k+1) dz); x and y wrap as the volume does, depth clamps.
TEST(VolumeSampler, NearestReadsTheVoxelWhoseCellHoldsThePoint) {
    std::mt19937 rng(31);
    std::uniform_real_distribution<double> u(-1, 2);
    for (const WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
        const VolumeShape shape{5, 3, 4, 6.0};  // dz = 1.5
        std::vector<float> values(shape.voxel_count());
        for (std::size_t v = 0; v < values.size(); ++v) values[v] = float(v);
        const VolumeSampler nearest(shape, wrap, values.data(), Lookup::Nearest);
        auto expected = [&](double x, double y, double z) {
            auto index = [wrap](double c, int n) {
                int i = int(std::floor(c));
                if (wrap == WrapMode::Repeat) return ((i % n) + n) % n;
                return std::clamp(i, 0, n - 1);
            };
            const int k = std::clamp(int(std::floor(z / 1.5)), 0, 3);
            return float((k * 3 + index(y, 3)) * 5 + index(x, 5));
        };
        for (int n = 0; n < 2000; ++n) {
            const double x = u(rng) * 5, y = u(rng) * 3, z = (u(rng) + 1) / 3 * 6.0;
            ASSERT_EQ(nearest(x, y, z), expected(x, y, z)) << to_string(wrap) << " at " << x << ", " << y << ", " << z;
        }
        // Cell borders belong to the cell above them.
        EXPECT_EQ(nearest(2.0, 1.0, 1.5), expected(2.0, 1.0, 1.5));
        EXPECT_EQ(nearest(2.0, 1.0, 1.5), values[shape.index(2, 1, 1)]);
        EXPECT_EQ(nearest(1.999, 0.999, 1.499), values[shape.index(1, 0, 0)]);
    }
}

TEST(ReliefTracer, ReadsTheLookupOfTheRefinedAndConeGridsAndRejectsUnknownOnes) {
    std::mt19937 rng(8);
    std::uniform_real_distribution<double> u(0, 1);
    const auto map = test::random_map(12, 10, 4);
    // A file without the key is trilinear, as every file was before nearest grids.
    Scene s(map, WrapMode::Repeat, 5, {.slices = 6, .refined = refined_options()});
    const ReliefTracer with_key(s.volume, *s.field);
    Volume without = s.volume;
    for (Grid& g : without.grids) g.parameters.erase(kParamLookup);
    const ReliefTracer without_key(without, *s.field);
    EXPECT_EQ(without_key.refined_lookup(), Lookup::Trilinear);
    for (int n = 0; n < 50; ++n) {
        const Direction d = sample_cone_direction(radians(80), rng);
        const double x = u(rng) * map.width, y = u(rng) * map.height;
        for (TraceVariant v : {TraceVariant::Refined, TraceVariant::Cones}) {
            TraceOptions o;
            o.variant = v;
            ASSERT_EQ(with_key.trace(x, y, d, o).t, without_key.trace(x, y, d, o).t);
        }
    }
    auto rejected = [&](const std::string& grid, const ParameterValue& value) {
        Volume broken = s.volume;
        broken.find(grid)->parameters[kParamLookup] = value;
        try {
            ReliefTracer tracer(broken, *s.field);
            ADD_FAILURE() << grid << " with lookup " << to_string(value) << " was accepted";
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find(kParamLookup), std::string::npos) << e.what();
        }
    };
    rejected(kRefinedGrid, std::string("cubic"));
    rejected(kRefinedGrid, std::int64_t(1));
    rejected("cone3", std::string("Nearest"));
    rejected("cone3", kLookupNearest);  // the refined grid is trilinear: one bake wrote them all

    // A nearest volume is stepped by nearest lookups: one fixed step from the top plane advances by
    // the value of the voxel whose cell holds the entry point (straight down: the refined grid).
    const Scene n(map, WrapMode::Repeat, 5, {.slices = 6, .refined = refined_options(Lookup::Nearest)});
    const ReliefTracer tracer(n.volume, *n.field);
    const std::vector<float>& refined = n.values(kRefinedGrid);
    TraceOptions o;
    o.mode = TraceMode::FixedSteps;
    o.fixed_steps = 1;
    int moved = 0;
    for (int k = 0; k < 200; ++k) {
        const double x = (3 * u(rng) - 1) * map.width, y = (3 * u(rng) - 1) * map.height;
        const int i = int(wrap_periodic(long(std::floor(x)), map.width)), j = int(wrap_periodic(long(std::floor(y)), map.height));
        const double value = refined[n.volume.shape.index(i, j, 0)];
        ASSERT_EQ(tracer.trace(x, y, Direction{0, 0, 1}, o).t, std::max(0.0, value)) << x << ", " << y;
        moved += value > 0;
    }
    EXPECT_GT(moved, 0);
}

TEST(ReliefTracer, TrajectoryIsTheFixedStepTraces) {
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> u(0, 1);
    const auto map = test::random_map(12, 10, 4);
    const Scene s(map, WrapMode::Repeat, 5, {.slices = 6, .refined = refined_options()});
    const ReliefTracer tracer(s.volume, *s.field);
    for (int n = 0; n < 40; ++n) {
        const Direction d = sample_cone_direction(radians(85), rng);
        const double x = u(rng) * map.width, y = u(rng) * map.height;
        for (TraceVariant v : {TraceVariant::Donnelly, TraceVariant::Refined, TraceVariant::Cones}) {
            std::vector<double> t(20);
            tracer.trajectory(x, y, d, v, t);
            for (int k = 1; k <= 20; ++k) {
                TraceOptions o;
                o.variant = v;
                o.mode = TraceMode::FixedSteps;
                o.fixed_steps = k;
                ASSERT_EQ(t[std::size_t(k - 1)], tracer.trace(x, y, d, o).t) << to_string(v) << " k " << k;
            }
        }
    }
}

TEST(ReliefTracer, VisibilityMatchesTheExactCaster) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(0, 1);
    int hidden = 0, seen = 0;
    for (const auto& [map, wrap] : test::tracer_maps()) {
        SCOPED_TRACE(map.name);
        const Scene s(map, wrap, 4, {.slices = 4});
        const ReliefTracer tracer(s.volume, *s.field);
        for (int n = 0; n < 200; ++n) {
            const double x = u(rng) * map.width, y = u(rng) * map.height;
            const double z = s.field->depth_at_texel(x, y);
            Direction up = sample_cone_direction(radians(80), rng);
            up.z = -up.z;
            const bool ours = tracer.visible(x, y, z, up);
            const double exact = s.caster->first_hit(Ray{x, y, z - 1e-5, up});
            // Skip grazing cases where the two differ only by where the start was lifted to.
            if (std::isfinite(exact) && exact < 1e-3) continue;
            EXPECT_EQ(ours, std::isinf(exact)) << "at (" << x << ", " << y << ", " << z << ")";
            (ours ? seen : hidden) += 1;
        }
    }
    EXPECT_GT(hidden, 50);  // the maps do hide points: the check is not vacuous
    EXPECT_GT(seen, 50);
}

TEST(SurfaceHit, LevelAndUpwardRaysEnd) {
    // A level ray above a flat floor never meets it and must not walk forever; an upward one leaves
    // through the top plane.
    const HeightField flat(6, 5, std::vector<float>(30, 3.0f), WrapMode::Repeat);
    EXPECT_TRUE(std::isinf(first_surface_hit_lattice(flat, 4.0, 1.2, 2.3, 1.0, {0.6, 0.8, 0.0}, std::numeric_limits<double>::infinity())));
    EXPECT_TRUE(std::isinf(first_surface_hit_lattice(flat, 4.0, 1.2, 2.3, 1.0, {0.0, 0.6, -0.8}, std::numeric_limits<double>::infinity())));
    const HeightField clamped(6, 5, std::vector<float>(30, 3.0f), WrapMode::Clamp);
    EXPECT_TRUE(std::isinf(first_surface_hit_lattice(clamped, 4.0, 1.2, 2.3, 1.0, {1.0, 0.0, 0.0}, std::numeric_limits<double>::infinity())));
}

TEST(TileCamera, LooksAtTheTileCentreFromItsElevation) {
    const TileCamera camera(64, 48);
    // An even image: the four pixels round the centre straddle the line of sight to the tile centre.
    double x = 0, y = 0, z = 0;
    for (int py : {49, 50})
        for (int px : {49, 50}) {
            const ViewRay r = camera.ray(px, py, 100).value();
            x += r.x / 4, y += r.y / 4, z += r.d.z / 4;
        }
    EXPECT_NEAR(x, 32, 0.5);
    EXPECT_NEAR(y, 24, 0.5);
    EXPECT_NEAR(z, std::sin(std::numbers::pi / 4), 0.02);  // 45 degrees up: that far down along the view
    for (int py = 0; py < 100; py += 9)
        for (int px = 0; px < 100; px += 9) {
            const std::optional<ViewRay> r = camera.ray(px, py, 100);
            ASSERT_TRUE(r);
            EXPECT_NEAR(r->d.x * r->d.x + r->d.y * r->d.y + r->d.z * r->d.z, 1.0, 1e-12);
        }
    // Pointing up at the sky (elevation below the horizon flips the view): no ray goes down.
    EXPECT_FALSE(TileCamera(64, 48, -std::numbers::pi / 4).ray(50, 50, 100));
}

TEST(ReliefTracer, ParsesVariantNames) {
    EXPECT_EQ(parse_trace_variant("cones"), TraceVariant::Cones);
    EXPECT_EQ(parse_trace_variant("donnelly"), TraceVariant::Donnelly);
    EXPECT_EQ(parse_trace_variant("refined"), TraceVariant::Refined);
    EXPECT_EQ(parse_trace_variant("donnelly_unsafe"), TraceVariant::DonnellyUnsafe);
    EXPECT_EQ(parse_trace_variant("refined_unsafe"), TraceVariant::RefinedUnsafe);
    // The unsafe variants also as earlier files named them; printed under their current names.
    EXPECT_EQ(parse_trace_variant("donnelly_exact"), TraceVariant::DonnellyUnsafe);
    EXPECT_EQ(parse_trace_variant("refined_exact"), TraceVariant::RefinedUnsafe);
    EXPECT_EQ(to_string(TraceVariant::DonnellyUnsafe), "donnelly_unsafe");
    EXPECT_EQ(to_string(TraceVariant::RefinedUnsafe), "refined_unsafe");
    EXPECT_FALSE(parse_trace_variant("pom"));
}

}  // namespace
}  // namespace reliefdf
