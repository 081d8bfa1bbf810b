// The fast Donnelly bake against the CGAL exact path: conservative everywhere, tight on average.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "reliefdf/bake/donnelly_distance.h"
#include "reliefdf/reference/exact_distance.h"
#include "../bake/src/cell_distance.h"
#include "test_support.h"

namespace reliefdf {
namespace {

using Case = test::MapCase;

std::string describe(const Case& c) {
    return c.map.name + " " + std::string(to_string(c.wrap)) + " " + std::to_string(c.map.width) + "x" +
           std::to_string(c.map.height) + "x" + std::to_string(c.slices) + " R=" + std::to_string(c.depth);
}

struct Comparison;
Comparison compare(const Case& c, int subdivision);

struct Comparison {
    double max_over = 0;        // fast - exact, must stay <= float slack
    double max_under = 0;       // exact - fast
    double mean_under = 0;      // over voxels outside the solid
    double max_under_near = 0;  // exact - fast where exact < 2 texels (the exactly baked band)
    std::size_t outside = 0;
    std::size_t zero_set_mismatches = 0;  // voxels where "stored 0" and "centre in the solid" disagree
};

Comparison compare(const Case& c, int subdivision = 1) {
    const HeightField field = test::make_field(c.map, c.wrap, c.depth);
    const VolumeShape shape{c.map.width, c.map.height, c.slices, c.depth};
    DonnellyOptions options;
    options.lateral_subdivision = subdivision;
    const auto fast = bake_donnelly(field, shape, options);
    const auto exact = bake_donnelly_exact(field, shape);
    Comparison r;
    double sum = 0;
    for (std::size_t v = 0; v < fast.size(); ++v) {
        r.max_over = std::max(r.max_over, double(fast[v]) - exact[v]);
        r.max_under = std::max(r.max_under, double(exact[v]) - fast[v]);
        if (exact[v] < 2.0) r.max_under_near = std::max(r.max_under_near, double(exact[v]) - fast[v]);
        if (exact[v] > 0) {
            sum += exact[v] - fast[v];
            ++r.outside;
        }
    }
    r.mean_under = r.outside ? sum / double(r.outside) : 0.0;
    const std::size_t slice = std::size_t(shape.width) * std::size_t(shape.height);
    for (std::size_t v = 0; v < fast.size(); ++v) {
        const bool solid = float(shape.slice_depth(int(v / slice))) >= field.depths()[v % slice];
        r.zero_set_mismatches += (fast[v] == 0.0f) != solid;
    }
    return r;
}

std::vector<Case> all_cases() {
    std::vector<Case> cases;
    for (WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
        for (auto& m : test::adversarial_maps()) {
            cases.push_back({m, wrap, 8, 4.0});
            cases.push_back({m, wrap, 3, 8.0});   // thick slices
            cases.push_back({m, wrap, 16, 2.0});  // thin slices
        }
        for (unsigned seed = 1; seed <= 6; ++seed) {
            cases.push_back({test::random_map(7 + seed, 5 + 2 * seed, seed), wrap, 6, 3.0 + seed});
            cases.push_back({test::smooth_map(16, 12 + seed, seed), wrap, 8, 4.0});
        }
    }
    return cases;
}

TEST(Donnelly, NeverExceedsExactDistance) {
    for (int s : {1, 2, 3}) {
        for (const Case& c : all_cases()) {
            const Comparison r = compare(c, s);
            EXPECT_LE(r.max_over, 1e-4 * c.depth) << describe(c) << " subdivision " << s;
            EXPECT_EQ(r.zero_set_mismatches, 0u) << describe(c) << " subdivision " << s << ": 0 exactly in the solid";
        }
    }
}

TEST(Donnelly, InterpolatedSliceAHairAboveTheSurfaceIsNotZero) {
    // Slice 5 of 16 (0.5 texel thick) is bounded from slices 4 and 6. A ramp of slope 0.5 passes
    // 2e-6 texel below the centre of column 4 there: slice 4 is nearer than 0.5 to the ramp and
    // slice 6 is inside, so every bound from the neighbours is 0, yet the voxel is outside.
    const VolumeShape shape{9, 3, 16, 8.0};
    const float z5 = float(shape.slice_depth(5));
    std::vector<float> depth(27);
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 9; ++i) depth[std::size_t(j * 9 + i)] = z5 + 2e-6f + 0.5f * float(i - 4);
    const HeightField field(9, 3, depth, WrapMode::Clamp);
    const auto v = bake_donnelly(field, shape);
    for (int j = 0; j < 3; ++j) {
        EXPECT_GT(v[std::size_t(5 * 27 + j * 9 + 4)], 0.0f) << "row " << j;
        EXPECT_EQ(v[std::size_t(6 * 27 + j * 9 + 4)], 0.0f) << "row " << j;
    }
}

TEST(Donnelly, FinerSiteLatticeIsTighter) {
    // Far from steep surfaces the bound improves with the site lattice (1/s texel).
    const test::TestMap stud = test::make_map("stud", 20, 20, [](int i, int j) {
        const double r2 = ((i - 9.5) * (i - 9.5) + (j - 9.5) * (j - 9.5)) / 36.0;
        return r2 < 1 ? 0.1 + 0.9 * std::sqrt(1 - r2) : 0.1;
    });
    for (const Case& c : {Case{stud, WrapMode::Repeat, 5, 10.0}, Case{test::adversarial_maps()[0], WrapMode::Repeat, 3, 8.0}}) {
        const Comparison s1 = compare(c, 1), s2 = compare(c, 2), s4 = compare(c, 4);
        EXPECT_LT(s2.mean_under, s1.mean_under) << describe(c);
        EXPECT_LT(s4.mean_under, s2.mean_under) << describe(c);
        EXPECT_LE(s4.max_under_near, 1e-4 * c.depth) << describe(c);
    }
}

TEST(Donnelly, TightOnAverageAndWithinOneVoxelDiagonal) {
    // The accuracy the docs state, per map at the default site lattice: mean underestimate <= 0.25 texel,
    // maximum <= one voxel diagonal.
    double worst_mean = 0;
    for (const Case& c : all_cases()) {
        const Comparison r = compare(c, DonnellyOptions{}.lateral_subdivision);
        const double dz = c.depth / c.slices;
        EXPECT_LE(r.max_under, std::sqrt(2.0 + dz * dz)) << describe(c);
        EXPECT_LE(r.mean_under, 0.25) << describe(c);
        worst_mean = std::max(worst_mean, r.mean_under);
    }
    RecordProperty("worst_map_mean_underestimate", std::to_string(worst_mean));
}

TEST(Donnelly, ExactWithinTwoTexelsOfTheSurface) {
    for (int s : {1, 2}) {
        for (const Case& c : all_cases()) {
            const Comparison r = compare(c, s);
            EXPECT_LE(r.max_under_near, 1e-4 * c.depth) << describe(c) << " subdivision " << s;
        }
    }
}

TEST(CellDistance, MatchesDenseSampling) {
    // Sampling the two triangles densely gives distances >= the exact one and converging to it.
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int trial = 0; trial < 300; ++trial) {
        const double d[4] = {4 * u(rng), 4 * u(rng), 4 * u(rng), 4 * u(rng)};  // d00 d10 d01 d11
        const double px = 3 * u(rng) - 1, py = 3 * u(rng) - 1, z = 4 * u(rng);
        const double exact = cell_squared_distance(px, py, z, d[0], d[1], d[2], d[3]);
        double sampled = std::numeric_limits<double>::infinity();
        const int n = 400;
        for (int b = 0; b <= n; ++b)
            for (int a = 0; a <= n; ++a) {
                const double x = double(a) / n, y = double(b) / n;
                const double depth = cell_depth(d[0], d[1], d[2], d[3], x, y);
                const double v = std::max(0.0, depth - z);
                sampled = std::min(sampled, (px - x) * (px - x) + (py - y) * (py - y) + v * v);
            }
        EXPECT_LE(exact, sampled + 1e-12) << trial;
        // Grid spacing 1/400 and slopes up to 4: the nearest sample is within ~0.01 of the true point.
        EXPECT_NEAR(std::sqrt(exact), std::sqrt(sampled), 0.02) << trial;
    }
}

TEST(Donnelly, IdenticalForAnyThreadCount) {
    const auto map = test::random_map(64, 48, 7);
    const HeightField field = test::make_field(map, WrapMode::Repeat, 8.0);
    const VolumeShape shape{64, 48, 12, 8.0};
    for (int s : {1, 2}) {
        DonnellyOptions options;
        options.lateral_subdivision = s;
        std::vector<float> one, two;
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
            one = bake_donnelly(field, shape, options);
        }
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
            two = bake_donnelly(field, shape, options);
        }
        ASSERT_EQ(one.size(), two.size());
        EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(float))) << "subdivision " << s;
    }
}

// The reference itself, against closed forms.
TEST(ExactDistance, FlatAndTiltedPlanes) {
    const int n = 8;
    const double R = 4.0;
    std::vector<float> flat(n * n, 1.5f);
    const HeightField flat_field(n, n, flat, WrapMode::Repeat);
    const ExactSurfaceDistance flat_exact(flat_field, R);
    EXPECT_NEAR(flat_exact.distance_lattice(3, 4, 0.25), 1.25, 1e-9);
    EXPECT_EQ(flat_exact.distance_lattice(3, 4, 2.0), 0.0);

    // Depth 0.5*x (clamp: no seam): distance from (x, z) above it is (0.5x - z) / sqrt(1.25).
    std::vector<float> ramp(n * n);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) ramp[j * n + i] = 0.5f * i;
    const HeightField ramp_field(n, n, ramp, WrapMode::Clamp);
    const ExactSurfaceDistance ramp_exact(ramp_field, R);
    EXPECT_NEAR(ramp_exact.distance_lattice(4, 3, 0.5), (2.0 - 0.5) / std::sqrt(1.25), 1e-9);
}

TEST(ExactDistance, SeamsWrap) {
    // A single raised texel at (0,0): with repeat it is also next to (n-1, n-1).
    const int n = 6;
    std::vector<float> depth(n * n, 4.0f);
    depth[0] = 0.0f;
    const HeightField repeat(n, n, depth, WrapMode::Repeat), clamp(n, n, depth, WrapMode::Clamp);
    const ExactSurfaceDistance er(repeat, 4.0), ec(clamp, 4.0);
    EXPECT_NEAR(er.distance_lattice(n - 1, n - 1, 0.5), er.distance_lattice(1, 1, 0.5), 1e-9);
    EXPECT_GT(ec.distance_lattice(n - 1, n - 1, 0.5), ec.distance_lattice(1, 1, 0.5) + 0.5);
}

}  // namespace
}  // namespace reliefdf
