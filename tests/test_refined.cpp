// The refined (cone-constrained) map and the directional cone maps against a brute-force
// reference: dense direction sampling with exact CGAL ray casts against the triangulated surface.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>
#include <array>

#include "reliefdf/reference/exact_distance.h"
#include "reliefdf/reference/exact_ray.h"
#include "reliefdf/bake/refined_unsafe.h"
#include "reliefdf/bake/refined_distance.h"
#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/volume_sampler.h"
#include "test_support.h"

namespace reliefdf {
namespace {

using test::make_map;
using test::TestMap;

double deg(double d) { return radians(d); }

double angle_between(const Direction& a, const Direction& b) {
    return std::acos(std::clamp(a.x * b.x + a.y * b.y + a.z * b.z, -1.0, 1.0));
}

/// Dense directions over a patch, edges included: rings every `step` in theta, azimuths every
/// `step` of arc.
/// The direction step of the brute-force references, scaled. Coarser directions make the brute force
/// a looser upper bound of the true infimum, never a wrong one; the sanitizer build (slow CGAL, and
/// there to find memory and UB errors in the same code paths) uses twice the release build's step.
#if defined(RELIEFDF_SANITIZER_BUILD)
constexpr double kBruteForceStepScale = 2;
#else
constexpr double kBruteForceStepScale = 1;
#endif

std::vector<Direction> dense_directions(const DirectionPatch& bin, double step) {
    std::vector<Direction> dirs;
    const int rings = std::max(1, int(std::ceil((bin.theta1 - bin.theta0) / step)));
    for (int r = 0; r <= rings; ++r) {
        const double theta = bin.theta0 + (bin.theta1 - bin.theta0) * r / rings;
        const int n = std::max(1, int(std::ceil((bin.phi1 - bin.phi0) * std::sin(theta) / step)));
        for (int s = 0; s <= n; ++s) dirs.push_back(direction_from_angles(theta, bin.phi0 + (bin.phi1 - bin.phi0) * s / n));
    }
    return dirs;
}

using Case = test::MapCase;
using test::Scene;

/// The case's Donnelly, refined and (with more than one bin) cone maps; the caster reaches the first
/// hit of every ray the binning admits (they travel at most depth * tan(max angle) sideways).
Scene bake(const Case& c, const RefinedOptions& options) {
    return Scene(c.map, c.wrap, c.depth, {.slices = c.slices, .refined = options, .max_ray_angle = options.binning.max_angle});
}

/// Brute-force refined value at a point (lattice x, y; depth z) over the given directions: the
/// shortest free length among those whose segment from the top plane reaches the point.
double brute_refined(const Scene& b, double x, double y, double z, const std::vector<Direction>& dirs) {
    if (z >= b.field->depth_at_lattice(x, y)) return 0;
    double best = std::numeric_limits<double>::infinity();
    for (const Direction& d : dirs) {
        const double t = z / d.z;
        const double hit = b.caster->first_hit_lattice(x - t * d.x, y - t * d.y, 0.0, d);
        if (hit >= t) best = std::min(best, hit - t);
    }
    return best;
}

/// The cone map of bin `bin`.
const std::vector<float>& cone_map(const Scene& b, int bin) { return b.values(cone_grid_name(bin)); }

std::vector<Case> refined_cases() {
    std::vector<Case> cases;
    auto add = [&](TestMap m, WrapMode wrap, int slices, double depth) { cases.push_back({std::move(m), wrap, slices, depth}); };
    add(make_map("spike", 9, 9, [](int i, int j) { return i == 4 && j == 4 ? 1.0 : 0.0; }), WrapMode::Repeat, 4, 4);
    add(make_map("pit", 9, 9, [](int i, int j) { return i == 4 && j == 4 ? 0.0 : 1.0; }), WrapMode::Repeat, 4, 4);
    add(make_map("thin_wall", 10, 8, [](int i, int) { return i == 3 ? 1.0 : 0.0; }), WrapMode::Repeat, 6, 6);
    add(make_map("slot", 10, 9, [](int i, int) { return i == 5 ? 0.0 : 1.0; }), WrapMode::Repeat, 6, 6);
    add(make_map("wide_slot", 12, 6, [](int i, int) { return i >= 3 && i < 9 ? 0.0 : 1.0; }), WrapMode::Repeat, 8, 8);
    add(make_map("deep_pit", 12, 12, [](int i, int j) { return std::max(std::abs(i - 6), std::abs(j - 6)) <= 3 ? 0.0 : 1.0; }),
        WrapMode::Repeat, 8, 10);
    add(make_map("seam_wall", 8, 8, [](int i, int) { return i == 0 ? 1.0 : 0.2; }), WrapMode::Repeat, 4, 4);
    add(make_map("seam_corner", 8, 8, [](int i, int j) { return i == 7 && j == 7 ? 1.0 : 0.0; }), WrapMode::Repeat, 4, 4);
    add(make_map("checker", 8, 8, [](int i, int j) { return (i + j) % 2 ? 1.0 : 0.0; }), WrapMode::Repeat, 4, 3);
    add(make_map("step_clamp", 10, 6, [](int i, int) { return i < 5 ? 0.0 : 1.0; }), WrapMode::Clamp, 4, 4);
    add(make_map("constant", 6, 5, [](int, int) { return 0.5; }), WrapMode::Repeat, 4, 4);
    add(test::random_map(8, 8, 3), WrapMode::Repeat, 4, 4);
    add(test::random_map(7, 9, 5), WrapMode::Clamp, 5, 3);
    add(test::smooth_map(12, 12, 7), WrapMode::Repeat, 6, 6);
    // Tall features seen from far away: long free flights, where the spread of a patch matters.
    add(make_map("tall_wall", 20, 3, [](int i, int) { return i == 0 ? 1.0 : 0.1; }), WrapMode::Repeat, 6, 12);
    add(make_map("tall_spikes", 10, 10, [](int i, int j) { return (i * 3 + j * 7) % 23 == 0 ? 1.0 : 0.0; }), WrapMode::Repeat, 6, 12);
    add(make_map("one_by_n", 1, 9, [](int, int j) { return j == 4 ? 1.0 : 0.0; }), WrapMode::Repeat, 4, 4);
    return cases;
}

RefinedOptions options_for_tests(int bands = 1, int sectors = 1, Lookup lookup = Lookup::Trilinear) {
    RefinedOptions o;
    o.binning.bands = bands;
    o.binning.sectors = sectors;
    o.directions = 96;
    o.lookup = lookup;
    return o;
}

TEST(DirectionBins, PatchesCoverEveryBinAndBinOfAgrees) {
    std::mt19937 rng(11);
    for (const ConeBinning binning : {ConeBinning{deg(80), 1, 1}, ConeBinning{deg(80), 2, 4}, ConeBinning{deg(60), 3, 8},
                                      ConeBinning{deg(85), 1, 2}, ConeBinning{deg(80), 4, 2, BandSpacing::Grazing},
                                      ConeBinning{deg(60), 3, 1, BandSpacing::Grazing}}) {
        for (int target : {16, 128, 300}) {
            const SweepDirections sweep = make_sweep_directions(binning, target);
            ASSERT_GE(int(sweep.patches.size()), target);
            const DirectionPatch cone{0, binning.max_angle, 0, 2 * std::numbers::pi, {}, 0};
            for (int n = 0; n < 4000; ++n) {
                const Direction d = sample_patch_direction(cone, rng);
                const int bin = binning.bin_of(d);
                ASSERT_GE(bin, 0);
                const DirectionPatch b = binning.bin(bin);
                const double theta = polar_angle(d), phi = azimuth(d);
                EXPECT_TRUE(theta >= b.theta0 - 1e-12 && theta <= b.theta1 + 1e-12 && phi >= b.phi0 - 1e-12 &&
                            phi <= b.phi1 + 1e-12);
                bool covered = false;
                for (std::size_t p = 0; p < sweep.patches.size() && !covered; ++p)
                    covered = sweep.patch_bin[p] == bin && angle_between(d, sweep.patches[p].centre) <= sweep.patches[p].half_angle;
                EXPECT_TRUE(covered) << "theta " << theta << " phi " << phi;
            }
        }
        EXPECT_EQ(binning.bin_of(direction_from_angles(binning.max_angle + 0.01, 0)), -1);
    }
}

TEST(DirectionBins, GrazingBandEdgesGrowTheSecantByEqualRatiosAndEndAtTheCone) {
    for (int bands : {1, 2, 4, 7}) {
        const ConeBinning binning{deg(80), bands, 1, BandSpacing::Grazing};
        EXPECT_EQ(binning.band_edge(0), 0.0);
        EXPECT_NEAR(binning.band_edge(bands), deg(80), 1e-12);
        const double ratio = std::pow(1 / std::cos(deg(80)), 1.0 / bands);
        for (int b = 0; b < bands; ++b)
            EXPECT_NEAR(std::cos(binning.band_edge(b)) / std::cos(binning.band_edge(b + 1)), ratio, 1e-9) << b << " of " << bands;
    }
    // Four bands: about 0-50, 50-65, 65-74, 74-80 degrees.
    const ConeBinning four{deg(80), 4, 1, BandSpacing::Grazing};
    EXPECT_NEAR(degrees(four.band_edge(1)), 49.8, 0.1);
    EXPECT_NEAR(degrees(four.band_edge(3)), 74.4, 0.1);
}

TEST(DirectionBins, HalfAngleBoundsDenseSamplesOfThePatch) {
    for (const DirectionPatch& p : {make_patch(0, 0.3, 0, 2 * std::numbers::pi), make_patch(0, 0.2, 0, 1.5), make_patch(1.0, 1.3, 2.0, 2.5),
                                    make_patch(0.5, 1.39, 4.0, 5.5)}) {
        for (const Direction& d : dense_directions(p, 0.002)) EXPECT_LE(angle_between(d, p.centre), p.half_angle);
    }
}

struct Gap {
    double sum = 0, max = 0;
    long n = 0;
};

TEST(Refined, NeverAboveBruteForceAndNeverBelowDonnellyMinusM) {
    const RefinedOptions options = options_for_tests();
    const DirectionPatch cone{0, options.binning.max_angle, 0, 2 * std::numbers::pi, {}, 0};
    const std::vector<Direction> dirs = dense_directions(cone, deg(2.5) * kBruteForceStepScale);
    Gap total;
    for (const Case& c : refined_cases()) {
        SCOPED_TRACE(c.map.name);
        const Scene b = bake(c, options);
        const VolumeShape& s = b.volume.shape;
        const std::vector<float>& refined = b.values("refined");
        const std::vector<float>& donnelly = b.values("donnelly");
        const float tol = float(1e-4 * s.depth_texels);
        const float m = float(b.number("refined", "support_radius_m"));
        EXPECT_NEAR(m, 0.5 * std::sqrt(2 + s.slice_thickness() * s.slice_thickness()), 1e-4);
        std::vector<double> brute(s.voxel_count());
        tbb::parallel_for(std::size_t(0), s.voxel_count(), [&](std::size_t v) {
            const int i = int(v % s.width), j = int(v / s.width % s.height), k = int(v / (std::size_t(s.width) * s.height));
            brute[v] = brute_refined(b, i, j, s.slice_depth(k), dirs);
        });
        Gap gap, over_donnelly, truth_over_donnelly;
        for (std::size_t v = 0; v < s.voxel_count(); ++v) {
            const float r = refined[v];
            ASSERT_TRUE(std::isfinite(r));
            // r is defined above the surface only. Below it the stored value may be positive: the
            // nearest reachable point can be far enough away for the interpolation slack to allow it.
            if (brute[v] > 0) {
                EXPECT_LE(r, brute[v] + tol) << "voxel " << v;
            }
            EXPECT_GE(r, donnelly[v] - m - tol) << "voxel " << v;
            if (brute[v] > 0) {
                gap.sum += brute[v] - r;
                gap.max = std::max(gap.max, brute[v] - r);
                ++gap.n;
                over_donnelly.sum += r - (donnelly[v] - m);
                ++over_donnelly.n;
                truth_over_donnelly.sum += brute[v] - donnelly[v];
            }
        }
        total.sum += gap.sum;
        total.n += gap.n;
        total.max += truth_over_donnelly.sum;  // (used as a second sum)
        std::cout << "  " << c.map.name << ": mean gap to brute force " << gap.sum / std::max(1L, gap.n) << " (max "
                  << gap.max << "), mean gain over donnelly - m " << over_donnelly.sum / std::max(1L, over_donnelly.n)
                  << ", brute force over donnelly " << truth_over_donnelly.sum / std::max(1L, gap.n) << " texels, "
                  << b.number("refined", "sweep_directions") << " sweep directions\n";
    }
    std::cout << "  all maps: mean gap to brute force " << total.sum / std::max(1L, total.n)
              << " texels; brute force over donnelly " << total.max / std::max(1L, total.n) << " texels\n";
}

/// The runtime property: along any admissible ray, the lookup (trilinear or nearest) at every point
/// before the true first hit is at most the remaining free length (the brute force of exactly that ray).
void expect_safe_along_rays(const Scene& b, const std::vector<float>& grid, const DirectionPatch& bin, int rays,
                            unsigned seed, const std::string& label, Lookup lookup = Lookup::Trilinear) {
    const VolumeShape& s = b.volume.shape;
    const VolumeSampler sample(s, b.field->wrap(), grid.data(), lookup);
    const double tol = 1e-4 * s.depth_texels;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    int failures = 0;
    for (int n = 0; n < rays && failures < 5; ++n) {
        const Direction d = sample_patch_direction(bin, rng);
        const double ex = texel_to_lattice(u(rng) * s.width), ey = texel_to_lattice(u(rng) * s.height);
        const double hit = b.caster->first_hit_lattice(ex, ey, 0.0, d);
        ASSERT_TRUE(std::isfinite(hit));
        for (int q = 0; q < 40; ++q) {
            const double t = hit * q / 40.0;
            const double x = ex + t * d.x, y = ey + t * d.y, z = t * d.z;
            if (b.field->wrap() == WrapMode::Clamp && (x < texel_to_lattice(0) || y < texel_to_lattice(0) || x > texel_to_lattice(s.width) || y > texel_to_lattice(s.height))) break;
            const double value = sample(lattice_to_texel(x), lattice_to_texel(y), z);
            if (value > hit - t + tol) {
                ADD_FAILURE() << label << ": value " << value << " > free length " << hit - t << " at (" << x << ", " << y
                              << ", " << z << ") along theta " << polar_angle(d) << " phi " << azimuth(d);
                ++failures;
                break;
            }
        }
    }
}

TEST(Refined, TrilinearLookupsNeverPassTheSurfaceAlongRandomRays) {
    const RefinedOptions options = options_for_tests();
    const DirectionPatch cone{0, options.binning.max_angle, 0, 2 * std::numbers::pi, {}, 0};
    unsigned seed = 1;
    for (const Case& c : refined_cases()) {
        SCOPED_TRACE(c.map.name);
        const Scene b = bake(c, options);
        expect_safe_along_rays(b, b.values("refined"), cone, 3000, seed++, "refined");
        // The Donnelly map is safe only once m is subtracted: the same check holds for it too.
        std::vector<float> safe_donnelly(b.values("donnelly"));
        for (float& v : safe_donnelly) v -= float(b.number("refined", "support_radius_m"));
        expect_safe_along_rays(b, safe_donnelly, cone, 1000, seed++, "donnelly - m");
    }
}

TEST(ConeMaps, EachBinIsSafeForItsDirectionsAndRefinedIsTheirMinimum) {
    const RefinedOptions options = options_for_tests(2, 4);
    unsigned seed = 100;
    for (const Case& c : refined_cases()) {
        SCOPED_TRACE(c.map.name);
        const Scene b = bake(c, options);
        ASSERT_EQ(b.volume.grids.size(), 2u + std::size_t(options.binning.count()));  // donnelly, refined, the cones
        std::vector<const std::vector<float>*> cones;
        for (int bin = 0; bin < options.binning.count(); ++bin) {
            cones.push_back(&cone_map(b, bin));
            expect_safe_along_rays(b, *cones.back(), options.binning.bin(bin), 600, seed++, "cone " + std::to_string(bin));
        }
        const std::vector<float>& refined = b.values("refined");
        for (std::size_t v = 0; v < b.volume.shape.voxel_count(); ++v) {
            float lowest = (*cones[0])[v];
            for (const auto* cone : cones) lowest = std::min(lowest, (*cone)[v]);
            ASSERT_EQ(refined[v], lowest);
        }
    }
}

TEST(ConeMaps, NeverAboveTheBruteForceOfTheirBin) {
    // Few, wide patches: the patch spread is what keeps the bound safe for off-centre directions.
    RefinedOptions options = options_for_tests(2, 4);
    options.directions = 24;
    for (const Case& c : refined_cases()) {
        if (c.map.width * c.map.height > 100 && c.map.name.rfind("tall", 0) != 0) continue;  // keep the brute force small
        SCOPED_TRACE(c.map.name);
        const Scene b = bake(c, options);
        const VolumeShape& s = b.volume.shape;
        const float tol = float(1e-4 * s.depth_texels);
        for (int bin = 0; bin < options.binning.count(); ++bin) {
            const std::vector<float>& cone = cone_map(b, bin);
            const std::vector<Direction> dirs = dense_directions(options.binning.bin(bin), deg(2) * kBruteForceStepScale);
            std::vector<double> brute(s.voxel_count());
            tbb::parallel_for(std::size_t(0), s.voxel_count(), [&](std::size_t v) {
                const int i = int(v % s.width), j = int(v / s.width % s.height), k = int(v / (std::size_t(s.width) * s.height));
                brute[v] = brute_refined(b, i, j, s.slice_depth(k), dirs);
            });
            int failures = 0;
            for (std::size_t v = 0; v < s.voxel_count() && failures < 5; ++v)
                if (brute[v] > 0 && cone[v] > brute[v] + tol) {
                    ADD_FAILURE() << "bin " << bin << " voxel " << v << ": " << cone[v] << " > brute force "
                                  << brute[v];
                    ++failures;
                }
        }
    }
}

TEST(ConeMaps, GrazingBinsStepFartherThanTheWholeConeOverFlatGround) {
    // Over a flat floor the whole-cone map cannot beat the vertical distance h; the band of
    // directions from 40 to 80 degrees travels h / cos(40) = 1.3 h. The conservative bound keeps
    // only part of that gain (docs/algorithms.md "How τ is bounded": the tube losses), but must keep some of it.
    const Case flat{make_map("flat", 16, 16, [](int, int) { return 0.0; }), WrapMode::Repeat, 16, 16};
    RefinedOptions options = options_for_tests(2, 1);
    options.binning.max_angle = deg(80);
    const Scene b = bake(flat, options);
    const VolumeShape& s = b.volume.shape;
    const std::vector<float>& refined = b.values("refined");
    const std::vector<float>& grazing = cone_map(b, 1);
    for (int k = 0; k < s.slices / 2; ++k) {
        const std::size_t v = s.index(5, 7, k);
        const double h = s.depth_texels - s.slice_depth(k);
        EXPECT_LE(refined[v], h + 1e-3);
        EXPECT_LE(grazing[v], h / std::cos(options.binning.bin(1).theta0) + 1e-3);
        EXPECT_GE(grazing[v], refined[v]);
        if (h >= 13) {
            EXPECT_GT(grazing[v], refined[v] + 0.25) << "slice " << k;
            std::cout << "h " << h << " cone " << grazing[v] << " refined " << refined[v] << "\n";
        }
    }
}

// Nearest-voxel maps (docs/algorithms.md, "Nearest-voxel lookups"): each voxel must bound r over its
// own cell only, x in [i, i+1), y in [j, j+1), z in [k dz, (k+1) dz) in texel space.

/// Points of voxel v's cell, in lattice x, y and depth z: one of its eight corners at random (the
/// farthest points from the centre, pulled in by 1e-6 voxel so that they lie in the cell) and
/// `random` uniform points. (The brute force per point is what the tests spend their time on.)
std::vector<std::array<double, 3>> cell_points(const VolumeShape& s, std::size_t v, int random, std::mt19937& rng) {
    const int i = int(v % s.width), j = int(v / s.width % s.height), k = int(v / (std::size_t(s.width) * s.height));
    const double dz = s.slice_thickness();
    // Texel (i + a, j + b) is lattice (i - 0.5 + a, j - 0.5 + b).
    auto at = [&](double a, double b, double c) { return std::array<double, 3>{i - 0.5 + a, j - 0.5 + b, (k + c) * dz}; };
    constexpr double lo = 1e-6, hi = 1 - 1e-6;
    const unsigned c = rng() % 8;
    std::vector<std::array<double, 3>> points{at(c & 1 ? hi : lo, c & 2 ? hi : lo, c & 4 ? hi : lo)};
    std::uniform_real_distribution<double> u(0, 1);
    for (int n = 0; n < random; ++n) points.push_back(at(u(rng), u(rng), u(rng)));
    return points;
}

/// Stored nearest values against the brute force at points of each voxel's cell (where a point lies
/// above the surface), and against donnelly - m everywhere. Returns the number of points checked.
long expect_nearest_map_bounded(const Scene& b, const std::vector<float>& grid, const std::vector<Direction>& dirs,
                                int random_points, const std::string& label) {
    const VolumeShape& s = b.volume.shape;
    const std::vector<float>& donnelly = b.values("donnelly");
    const float tol = float(1e-4 * s.depth_texels);
    const float m = float(b.number("refined", "support_radius_m"));
    std::vector<double> lowest(s.voxel_count());
    std::vector<long> checked(s.voxel_count());
    tbb::parallel_for(std::size_t(0), s.voxel_count(), [&](std::size_t v) {
        std::mt19937 rng(unsigned(v) * 7919u + 1u);
        double low = std::numeric_limits<double>::infinity();
        for (const auto& [x, y, z] : cell_points(s, v, random_points, rng)) {
            // Clamp tiles: a cell on the border reaches half a texel beyond the outermost samples.
            if (b.field->wrap() == WrapMode::Clamp && (x < 0 || y < 0 || x > s.width - 1 || y > s.height - 1)) continue;
            const double r = brute_refined(b, x, y, z, dirs);
            if (r > 0) low = std::min(low, r), ++checked[v];
        }
        lowest[v] = low;
    });
    long points = 0, failures = 0;
    for (std::size_t v = 0; v < s.voxel_count(); ++v) {
        points += checked[v];
        if (failures < 5 && grid[v] > lowest[v] + tol) {
            ADD_FAILURE() << label << " voxel " << v << ": " << grid[v] << " > brute force " << lowest[v] << " in its cell";
            ++failures;
        }
        if (failures < 5 && grid[v] < donnelly[v] - m - tol) {
            ADD_FAILURE() << label << " voxel " << v << ": " << grid[v] << " < donnelly - m = " << donnelly[v] - m;
            ++failures;
        }
    }
    return points;
}

TEST(Refined, NearestMapNeverAboveTheBruteForceOverEachVoxelsCellNorBelowDonnellyMinusM) {
    const RefinedOptions options = options_for_tests(1, 1, Lookup::Nearest);
    const DirectionPatch cone{0, options.binning.max_angle, 0, 2 * std::numbers::pi, {}, 0};
    const std::vector<Direction> dirs = dense_directions(cone, deg(2.5) * kBruteForceStepScale);
    double gain_nearest = 0, gain_trilinear = 0;
    long voxels = 0;
    for (const Case& c : refined_cases()) {
        SCOPED_TRACE(c.map.name);
        const Scene b = bake(c, options);
        EXPECT_EQ(b.volume.find("refined")->parameters.at(kParamLookup), ParameterValue(kLookupNearest));
        EXPECT_GT(expect_nearest_map_bounded(b, b.values("refined"), dirs, 1, "refined"), 0);
        // Tighter than the trilinear map of the same sweep: no support ball and no -m margin.
        const Scene t = bake(c, options_for_tests());
        const std::vector<float>& donnelly = b.values("donnelly");
        const float m = float(b.number("refined", "support_radius_m"));
        for (std::size_t v = 0; v < donnelly.size(); ++v)
            if (donnelly[v] > 0) {
                gain_nearest += b.values("refined")[v] - (donnelly[v] - m);
                gain_trilinear += t.values("refined")[v] - (donnelly[v] - m);
                ++voxels;
            }
    }
    std::cout << "  mean gain over donnelly - m outside the solid: nearest " << gain_nearest / double(voxels) << ", trilinear "
              << gain_trilinear / double(voxels) << " texels\n";
    EXPECT_GT(gain_nearest, gain_trilinear);
}

TEST(Refined, NearestLookupsNeverPassTheSurfaceAlongRandomRays) {
    const RefinedOptions options = options_for_tests(1, 1, Lookup::Nearest);
    const DirectionPatch cone{0, options.binning.max_angle, 0, 2 * std::numbers::pi, {}, 0};
    unsigned seed = 500;
    for (const Case& c : refined_cases()) {
        SCOPED_TRACE(c.map.name);
        const Scene b = bake(c, options);
        expect_safe_along_rays(b, b.values("refined"), cone, 3000, seed++, "nearest refined", Lookup::Nearest);
    }
}

TEST(ConeMaps, NearestBinsAreSafeAlongRandomRaysAndNeverAboveTheirBruteForceOverEachCell) {
    RefinedOptions options = options_for_tests(2, 4, Lookup::Nearest);
    unsigned seed = 700;
    for (const Case& c : refined_cases()) {
        SCOPED_TRACE(c.map.name);
        const Scene b = bake(c, options);
        for (int bin = 0; bin < options.binning.count(); ++bin) {
            const std::string name = cone_grid_name(bin);
            EXPECT_EQ(b.volume.find(name)->parameters.at(kParamLookup), ParameterValue(kLookupNearest));
            expect_safe_along_rays(b, cone_map(b, bin), options.binning.bin(bin), 600, seed++, name, Lookup::Nearest);
            // The brute force per cell is the expensive part: the small maps and the tall ones only.
            if (c.map.width * c.map.height > 100 && c.map.name.rfind("tall", 0) != 0) continue;
            const std::vector<Direction> dirs = dense_directions(options.binning.bin(bin), deg(2) * kBruteForceStepScale);
            expect_nearest_map_bounded(b, cone_map(b, bin), dirs, 0, name);
        }
    }
}

TEST(ConeMaps, GrazingSpacedBinsAreSafeForTheirDirections) {
    RefinedOptions options = options_for_tests(3, 2);
    options.binning.spacing = BandSpacing::Grazing;
    unsigned seed = 300;
    for (const Case& c : refined_cases()) {
        SCOPED_TRACE(c.map.name);
        const Scene b = bake(c, options);
        ASSERT_EQ(b.volume.find("cone0")->parameters.at(kParamConeBandSpacing), ParameterValue(std::string("grazing")));
        for (int bin = 0; bin < options.binning.count(); ++bin)
            expect_safe_along_rays(b, cone_map(b, bin), options.binning.bin(bin), 500, seed++, "cone " + std::to_string(bin));
    }
}

TEST(ConeMaps, TheGrazingSpacedLastBandStoresMoreOverFlatGroundThanTheEqualOne) {
    // Three bands over 80 degrees: equal angles give the last band 53-80 (free length at most
    // h / cos 53 = 1.7 h over a floor h down), grazing spacing 72-80 (3.2 h).
    const Case flat{make_map("flat", 16, 16, [](int, int) { return 0.0; }), WrapMode::Repeat, 16, 16};
    RefinedOptions equal = options_for_tests(3, 1), grazing = equal;
    grazing.binning.spacing = BandSpacing::Grazing;
    const Scene e = bake(flat, equal), g = bake(flat, grazing);
    const VolumeShape& s = e.volume.shape;
    for (int k = 0; k < s.slices / 2; ++k) {
        const std::size_t v = s.index(5, 7, k);
        const double h = s.depth_texels - s.slice_depth(k);
        const double last_equal = cone_map(e, 2)[v], last_grazing = cone_map(g, 2)[v];
        EXPECT_LE(last_grazing, h / std::cos(grazing.binning.band_edge(2)) + 1e-3);
        if (h >= 10) {
            EXPECT_GT(last_grazing, last_equal * 1.3) << "slice " << k << ": " << last_grazing << " vs " << last_equal;
        }
    }
}

TEST(RefinedUnsafe, NoFartherThanTheToleranceAboveADenseBruteForceAndNeverBelowTheDistance) {
    const double tolerance = RefinedUnsafeOptions{}.tolerance;
    Gap above_brute;  // how far refined_unsafe lies below the brute force (it may: the brute force is sampled)
    for (const Case& c : refined_cases()) {
        if (c.map.width * c.map.height > 100 && c.map.name.rfind("tall", 0) != 0) continue;  // keep the brute force small
        SCOPED_TRACE(c.map.name);
        const Scene b(c.map, c.wrap, c.depth,
                      {.slices = c.slices, .unsafe = {.refined_unsafe = true}, .max_ray_angle = deg(80)});
        const Grid* grid = b.volume.find(kRefinedUnsafeGrid);
        ASSERT_NE(grid, nullptr);
        EXPECT_FALSE(is_safe(*grid));
        const VolumeShape& s = b.volume.shape;
        const std::vector<float>& r = grid->values;
        const std::vector<Direction> dirs = dense_directions({0, deg(80), 0, 2 * std::numbers::pi, {}, 0}, deg(2) * kBruteForceStepScale);
        const ExactSurfaceDistance distance(*b.field, 2 * c.depth + 4);
        std::vector<double> brute(s.voxel_count()), nearest(s.voxel_count());
        tbb::parallel_for(std::size_t(0), s.voxel_count(), [&](std::size_t v) {
            const int i = int(v % s.width), j = int(v / s.width % s.height), k = int(v / (std::size_t(s.width) * s.height));
            brute[v] = brute_refined(b, i, j, s.slice_depth(k), dirs);
            nearest[v] = distance.distance_lattice(i, j, s.slice_depth(k));
        });
        int failures = 0;
        for (std::size_t v = 0; v < s.voxel_count() && failures < 5; ++v) {
            if (brute[v] == 0) {
                EXPECT_EQ(r[v], 0.0f) << "voxel " << v << " is in the solid";
                continue;
            }
            const bool ok = r[v] <= brute[v] + tolerance + 1e-5 && r[v] >= nearest[v] - 1e-4;
            if (!ok) {
                ADD_FAILURE() << "voxel " << v << ": refined_unsafe " << r[v] << ", brute force " << brute[v]
                              << ", distance " << nearest[v];
                ++failures;
            }
            above_brute.sum += brute[v] - r[v];
            above_brute.max = std::max(above_brute.max, brute[v] - r[v]);
            ++above_brute.n;
        }
    }
    std::cout << "refined_unsafe below the 2-degree brute force: mean " << above_brute.sum / double(above_brute.n) << ", max "
              << above_brute.max << " texels over " << above_brute.n << " voxels\n";
}

TEST(Refined, ByteIdenticalForAnyThreadCount) {
    const Case c{test::random_map(24, 20, 9), WrapMode::Repeat, 8, 6};
    for (const Lookup lookup : {Lookup::Trilinear, Lookup::Nearest}) {
        std::vector<float> first;
        for (int threads : {1, 2, 3}) {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
            const Scene b = bake(c, options_for_tests(2, 2, lookup));
            if (first.empty()) first = b.values("refined");
            else
                EXPECT_EQ(first, b.values("refined")) << to_string(lookup) << ", " << threads << " threads";
        }
    }
}

}  // namespace
}  // namespace reliefdf
