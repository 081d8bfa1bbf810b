// bake_volume, the one way a volume is assembled, and what ReliefTracer demands of a volume: every
// parameter it steps by, and a complete set of cone grids, or a clear std::invalid_argument.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "reliefdf/runtime/angles.h"
#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/image/height_map_loader.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/volume_schema.h"
#include "test_maps.h"

namespace reliefdf {
namespace {

constexpr double kDepth = 3.0;

HeightField field_of(const test::TestMap& map, WrapMode wrap = WrapMode::Repeat) {
    return HeightField(map.width, map.height, heights_to_depths(map.heights, kDepth, false), wrap);
}

BakeOptions options_for(BakeVariant variant, int cone_bins = 0) {
    BakeOptions o;
    o.slices = 6;
    o.depth_texels = kDepth;
    o.variant = variant;
    o.directions = 24;
    o.cone_bins = cone_bins;
    o.cone_sectors = 2;
    return o;
}

std::vector<std::string> names(const Volume& v) {
    std::vector<std::string> out;
    for (const Grid& g : v.grids) out.push_back(g.name);
    return out;
}

/// The value of a numeric parameter; -1 (never a valid one here) when it is missing or a string.
double number(const Grid& g, const std::string& key) {
    const auto it = g.parameters.find(key);
    return it == g.parameters.end() ? -1 : as_number(it->second).value_or(-1);
}

TEST(BakeVolume, HoldsTheGridsOfTheVariantInOrderWithTheSurfaceAndShape) {
    const HeightField field = field_of(test::random_map(9, 7, 3));
    EXPECT_EQ(names(bake_volume(field, options_for(BakeVariant::Donnelly))), std::vector<std::string>{kDonnellyGrid});
    EXPECT_EQ(names(bake_volume(field, options_for(BakeVariant::Refined))), std::vector<std::string>{kRefinedGrid});
    const Volume both = bake_volume(field, options_for(BakeVariant::Both, 4));
    EXPECT_EQ(names(both), (std::vector<std::string>{"donnelly", "refined", "cone0", "cone1", "cone2", "cone3"}));
    EXPECT_EQ(both.shape, (VolumeShape{9, 7, 6, kDepth}));
    EXPECT_EQ(both.wrap, WrapMode::Repeat);
    EXPECT_EQ(both.surface_depth, field.depths());
    for (const Grid& g : both.grids) EXPECT_EQ(g.values.size(), both.shape.voxel_count()) << g.name;
    for (const BakeOptions& o : {options_for(BakeVariant::Donnelly), options_for(BakeVariant::Refined),
                                 options_for(BakeVariant::Both), options_for(BakeVariant::Refined, 6)})
        EXPECT_EQ(std::size_t(grid_count(o)), bake_volume(field, o).grids.size()) << to_string(o.variant);
}

TEST(BakeVolume, GridsEqualTheComponentBakesTheyAreMadeOf) {
    for (const WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
        const HeightField field = field_of(test::smooth_map(10, 8, 5), wrap);
        const BakeOptions o = options_for(BakeVariant::Both, 4);
        const Volume v = bake_volume(field, o);
        const std::vector<float> donnelly = bake_donnelly(field, v.shape);
        RefinedOptions r;
        r.binning = {radians(o.max_angle_deg), 2, 2};
        r.directions = o.directions;
        const RefinedMaps maps = bake_refined(field, v.shape, donnelly, r);
        EXPECT_EQ(v.find(kDonnellyGrid)->values, donnelly);
        EXPECT_EQ(v.find(kRefinedGrid)->values, maps.refined);
        for (int b = 0; b < 4; ++b) EXPECT_EQ(v.find(cone_grid_name(b))->values, maps.cones[std::size_t(b)]) << b;
    }
}

TEST(BakeVolume, AHorizonMapIsTheHorizonBakeOfTheSameSamplesAndLeavesTheGridsAlone) {
    for (const WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
        const HeightField field = field_of(test::smooth_map(10, 8, 5), wrap);
        BakeOptions o = options_for(BakeVariant::Both);
        const Volume plain = bake_volume(field, o);
        EXPECT_FALSE(plain.horizon.has_value());
        o.horizon = HorizonOptions{.sectors = 12, .min_elevation_deg = 3};
        int horizon_reports = 0;
        o.progress = [&](BakeStage stage, int, int) { horizon_reports += stage == BakeStage::Horizon; };
        const Volume v = bake_volume(field, o);
        ASSERT_TRUE(v.horizon.has_value());
        const HorizonMap direct = bake_horizon_map(field, *o.horizon);
        EXPECT_EQ(v.horizon->sectors(), 12);
        EXPECT_EQ(v.horizon->wrap(), wrap);
        EXPECT_DOUBLE_EQ(v.horizon->min_elevation(), radians(3));
        EXPECT_EQ(v.horizon->values(), direct.values());
        EXPECT_EQ(horizon_reports, field.height());  // one report per row
        ASSERT_EQ(names(v), names(plain));
        for (std::size_t g = 0; g < v.grids.size(); ++g) EXPECT_EQ(v.grids[g].values, plain.grids[g].values) << v.grids[g].name;
        EXPECT_GT(bake_peak_bytes(10, 8, o), bake_peak_bytes(10, 8, options_for(BakeVariant::Both)));
        o.horizon->sectors = kMinHorizonSectors - 1;
        EXPECT_THROW(bake_volume(field, o), std::invalid_argument);
    }
}

TEST(BakeVolume, RecordsTheConeAndBinsEveryRefinedAndConeGridIsSteppedBy) {
    const Volume v = bake_volume(field_of(test::random_map(8, 8, 1)), options_for(BakeVariant::Refined, 6));
    ASSERT_EQ(v.grids.size(), 7u);
    for (const Grid& g : v.grids) {
        EXPECT_EQ(number(g, kParamMaxAngleDeg), 80) << g.name;
        EXPECT_EQ(number(g, kParamConeBands), 3) << g.name;
        EXPECT_EQ(number(g, kParamConeSectors), 2) << g.name;
    }
    // Each cone grid names its bin and the bin's patch: 3 equal polar bands of 80/3 degrees times
    // 2 azimuth sectors of 180, bin = band * 2 + sector.
    for (int b = 0; b < 6; ++b) {
        const Grid& g = *v.find(cone_grid_name(b));
        const int band = b / 2, sector = b % 2;
        EXPECT_EQ(number(g, kParamConeBin), b);
        EXPECT_EQ(number(g, kParamConeBand), band);
        EXPECT_EQ(number(g, kParamConeSector), sector);
        EXPECT_NEAR(number(g, kParamThetaMinDeg), 80.0 * band / 3, 1e-9);
        EXPECT_NEAR(number(g, kParamThetaMaxDeg), 80.0 * (band + 1) / 3, 1e-9);
        EXPECT_NEAR(number(g, kParamPhiMinDeg), 180.0 * sector, 1e-9);
        EXPECT_NEAR(number(g, kParamPhiMaxDeg), 180.0 * (sector + 1), 1e-9);
    }
    // What the tracer reads back is what was asked for.
    const HeightField field = field_of(test::random_map(8, 8, 1));
    const ReliefTracer tracer(v, field);
    ASSERT_NE(tracer.binning(), nullptr);
    EXPECT_EQ(tracer.binning()->bands, 3);
    EXPECT_EQ(tracer.binning()->sectors, 2);
    EXPECT_DOUBLE_EQ(tracer.binning()->max_angle, radians(80));
}

TEST(BakeVolume, RejectsInconsistentOptions) {
    const HeightField field = field_of(test::random_map(6, 6, 2));
    BakeOptions o = options_for(BakeVariant::Donnelly, 4);
    EXPECT_THROW(bake_volume(field, o), std::invalid_argument);  // cones without the refined map
    o = options_for(BakeVariant::Both, 3);                       // 3 bins in 2 sectors
    EXPECT_THROW(bake_volume(field, o), std::invalid_argument);
    o = options_for(BakeVariant::Both);
    o.depth_texels = kDepth / 2;  // the field's depths reach kDepth
    EXPECT_THROW(bake_volume(field, o), std::invalid_argument);
    o.depth_texels = 0;
    EXPECT_THROW(bake_volume(field, o), std::invalid_argument);
}

TEST(BakeVolume, ParsesAndNamesItsVariants) {
    for (const BakeVariant v : {BakeVariant::Donnelly, BakeVariant::Refined, BakeVariant::Both})
        EXPECT_EQ(parse_bake_variant(to_string(v)), v);
    EXPECT_EQ(parse_bake_variant("cones"), std::nullopt);
}

TEST(BakeVolume, ParsesVariantListsWithTheUnsafeVariantsEachOnce) {
    const std::optional<BakeVariants> all = parse_bake_variants("both,donnelly_unsafe,refined_unsafe");
    ASSERT_TRUE(all);
    EXPECT_EQ(all->safe, BakeVariant::Both);
    EXPECT_TRUE(all->unsafe.donnelly_unsafe && all->unsafe.refined_unsafe);
    EXPECT_EQ(to_string(*all), "both,donnelly_unsafe,refined_unsafe");
    EXPECT_EQ(parse_bake_variants("refined,donnelly")->safe, BakeVariant::Both);
    const std::optional<BakeVariants> unsafe_only = parse_bake_variants("refined_unsafe");
    ASSERT_TRUE(unsafe_only);
    EXPECT_EQ(unsafe_only->safe, BakeVariant::None);
    EXPECT_EQ(to_string(*unsafe_only), "refined_unsafe");
    for (const char* text : {"donnelly", "refined", "both", "donnelly,refined_unsafe"})
        EXPECT_EQ(to_string(*parse_bake_variants(text)), text);
    for (const char* bad : {"", ",", "donnelly,", "both,refined", "refined_unsafe,refined_unsafe", "cones", "donnelly exact",
                            "Donnelly"})
        EXPECT_EQ(parse_bake_variants(bad), std::nullopt) << "'" << bad << "'";
}

TEST(BakeVolume, TakesTheUnsafeVariantsUnderTheNamesOfEarlierFilesAndGivesTheirCurrentNames) {
    const std::optional<BakeVariants> earlier = parse_bake_variants("donnelly,donnelly_exact,refined_exact");
    ASSERT_TRUE(earlier);
    EXPECT_EQ(earlier->safe, BakeVariant::Donnelly);
    EXPECT_TRUE(earlier->unsafe.donnelly_unsafe && earlier->unsafe.refined_unsafe);
    EXPECT_EQ(to_string(*earlier), "donnelly,donnelly_unsafe,refined_unsafe");
    // Two spellings of one variant name it twice.
    EXPECT_EQ(parse_bake_variants("refined_exact,refined_unsafe"), std::nullopt);
}

TEST(BakeVolume, AddsTheUnsafeVariantsMarkedUnsafeAfterTheSafeGrids) {
    const HeightField field = field_of(test::random_map(9, 7, 3));
    BakeOptions o = options_for(BakeVariant::Both, 2);
    o.unsafe = {.donnelly_unsafe = true, .refined_unsafe = true};
    EXPECT_EQ(grid_count(o), 6);
    const Volume v = bake_volume(field, o);
    EXPECT_EQ(names(v), (std::vector<std::string>{"donnelly", "refined", "cone0", "cone1", "donnelly_unsafe", "refined_unsafe"}));
    for (const Grid& g : v.grids)
        EXPECT_EQ(is_safe(g), g.name != kDonnellyUnsafeGrid && g.name != kRefinedUnsafeGrid) << g.name;
    // donnelly_unsafe is the Donnelly map itself (stepped without -m); refined_unsafe is r, never below it.
    EXPECT_EQ(v.find(kDonnellyUnsafeGrid)->values, v.find(kDonnellyGrid)->values);
    EXPECT_EQ(number(*v.find(kRefinedUnsafeGrid), kParamMaxAngleDeg), o.max_angle_deg);
    const std::vector<float>& r = v.find(kRefinedUnsafeGrid)->values;
    const std::vector<float>& donnelly = v.find(kDonnellyGrid)->values;
    for (std::size_t i = 0; i < r.size(); ++i) ASSERT_GE(r[i], donnelly[i] - 1e-5f) << i;
    // The unsafe grids alone are a volume too, and the tracer steps it.
    BakeOptions only = options_for(BakeVariant::None);
    only.unsafe.refined_unsafe = true;
    const Volume alone = bake_volume(field, only);
    EXPECT_EQ(names(alone), std::vector<std::string>{kRefinedUnsafeGrid});
    EXPECT_NO_THROW(ReliefTracer(alone, field));
    EXPECT_THROW(bake_volume(field, options_for(BakeVariant::None)), std::invalid_argument);  // no grid at all
}

TEST(VolumeSchema, ConeGridNamesRoundTripAndNothingElseParses) {
    for (const int b : {0, 1, 9, 10, 255}) EXPECT_EQ(parse_cone_grid_name(cone_grid_name(b)), b);
    for (const char* other : {"cones", "cone-1", "cone07", "cone1x", "refined", "Cone1", "cone99999999999"})
        EXPECT_EQ(parse_cone_grid_name(other), std::nullopt) << other;
    const std::string prefix_alone = cone_grid_name(7).substr(0, cone_grid_name(7).size() - 1);
    EXPECT_EQ(parse_cone_grid_name(prefix_alone), std::nullopt) << prefix_alone;
}

// --- What the tracer demands of a volume ----------------------------------------------------

struct TracerContract : ::testing::Test {
    HeightField field = field_of(test::random_map(8, 6, 4));
    Volume volume = bake_volume(field, options_for(BakeVariant::Both, 4));

    Grid& grid(const std::string& name) { return *volume.find(name); }
    /// The message of the std::invalid_argument the constructor throws, or "" if it does not.
    std::string rejection() const {
        try {
            const ReliefTracer tracer(volume, field);
        } catch (const std::invalid_argument& e) {
            return e.what();
        }
        return "";
    }
};

TEST_F(TracerContract, AcceptsWhatBakeVolumeWrites) { EXPECT_EQ(rejection(), ""); }

TEST_F(TracerContract, RejectsARefinedGridWithoutEachParameterItStepsBy) {
    for (const std::string& key : {kParamMaxAngleDeg, kParamConeBands, kParamConeSectors}) {
        SCOPED_TRACE(key);
        Volume saved = volume;
        grid(kRefinedGrid).parameters.erase(key);
        const std::string message = rejection();
        EXPECT_NE(message.find("grid 'refined' lacks the parameter '" + key + "'"), std::string::npos) << message;
        volume = std::move(saved);
    }
}

TEST_F(TracerContract, RejectsNonNumericAndOutOfRangeConeParameters) {
    struct Row {
        std::string key;
        ParameterValue value;
        std::string message;
    };
    const std::string angle = "has " + kParamMaxAngleDeg + " = ";
    auto bins = [](const std::string& bands_by_sectors) {
        return "has " + kParamConeBands + " x " + kParamConeSectors + " = " + bands_by_sectors +
               ", not whole numbers >= 1 with at most 65536 bins";
    };
    const std::vector<Row> rows = {
        {kParamMaxAngleDeg, std::string("80"), "has a non-numeric parameter '" + kParamMaxAngleDeg + "'"},
        {kParamMaxAngleDeg, 90.0, angle + "90, outside (0, 90)"},
        {kParamMaxAngleDeg, 0.0, angle + "0, outside (0, 90)"},
        {kParamMaxAngleDeg, std::nan(""), angle + "nan, outside (0, 90)"},
        {kParamConeBands, std::int64_t(0), bins("0 x 2")},
        {kParamConeSectors, 1.5, bins("2 x 1.5")},
        {kParamConeBands, std::int64_t(1) << 40, bins("1099511627776 x 2")}};
    for (const Row& row : rows) {
        SCOPED_TRACE(row.key + " = " + to_string(row.value));
        Volume saved = volume;
        grid(kRefinedGrid).parameters[row.key] = row.value;
        const std::string message = rejection();
        EXPECT_NE(message.find("ReliefTracer: grid 'refined' " + row.message), std::string::npos) << message;
        volume = std::move(saved);
    }
}

TEST_F(TracerContract, RejectsAnIncompleteSetOfConeGrids) {
    volume.grids.erase(volume.grids.begin() + 3);  // cone1 of cone0..cone3
    EXPECT_NE(rejection().find("has 4 cone bins, but the volume has no grid 'cone1'"), std::string::npos) << rejection();
}

TEST_F(TracerContract, RejectsConeGridsTheBinningDoesNotName) {
    Grid extra = grid("cone3");
    extra.name = cone_grid_name(4);
    volume.grids.push_back(extra);
    EXPECT_NE(rejection().find("grid 'cone4' is not a bin"), std::string::npos) << rejection();
    // Without cone bins (1 x 1), any cone grid is surplus.
    Volume plain = bake_volume(field, options_for(BakeVariant::Both));
    plain.grids.push_back(extra);
    volume = plain;
    EXPECT_NE(rejection().find("grid 'cone4' is not a bin of the refined grid's 0 cone bins"), std::string::npos) << rejection();
}

TEST_F(TracerContract, ADonnellyGridNeedsNoParameters) {
    Volume donnelly_only = bake_volume(field, options_for(BakeVariant::Donnelly));
    donnelly_only.find(kDonnellyGrid)->parameters.clear();
    volume = donnelly_only;
    EXPECT_EQ(rejection(), "");
}

}  // namespace
}  // namespace reliefdf
