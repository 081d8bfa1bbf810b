// The horizon map (horizon_map.h, horizon_bake.h): its exact horizon against a dense walk along the
// ray, and its visibility answers along the stored azimuths against ReliefTracer::visible.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/bake/horizon_bake.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/surface_hit.h"
#include "test_support.h"

namespace reliefdf {
namespace {

/// The maps of the tracer tests (random, smooth and adversarial shapes, one clamped), 16 texels deep.
std::vector<std::pair<HeightField, WrapMode>> fields() {
    std::vector<std::pair<HeightField, WrapMode>> out;
    for (const auto& [map, wrap] : test::tracer_maps()) out.emplace_back(test::make_field(map, wrap, 16.0), wrap);
    return out;
}

TEST(HorizonMap, TheHorizonIsWhereAnUpwardRayFromTheSampleStartsToClearTheRelief) {
    std::mt19937 rng(3);
    int resolved = 0;
    for (const auto& [field, wrap] : fields()) {
        std::uniform_int_distribution<long> i_of(0, field.width() - 1), j_of(0, field.height() - 1);
        std::uniform_real_distribution<double> phi_of(0, 2 * std::numbers::pi);
        const double min_tan = std::tan(radians(2));
        for (int n = 0; n < 40; ++n) {
            const long i = i_of(rng), j = j_of(rng);
            const double phi = phi_of(rng);
            const double exact = horizon_tangent(field, i, j, phi, min_tan);
            // No point of a dense walk (every 1/64 texel, as far as any relief could rise above 2
            // degrees) rises higher: the crossings miss nothing.
            const double d0 = field.sample(i, j), reach = (d0 - field.min_depth()) / min_tan;
            double dense = 0;
            for (double t = 1.0 / 64; t <= reach; t += 1.0 / 64)
                dense = std::max(dense, (d0 - field.depth_at_lattice(i + t * std::cos(phi), j + t * std::sin(phi))) / t);
            EXPECT_LE(std::max(dense, min_tan), std::max(exact, min_tan) + 1e-9) << "the crossings missed a higher point";
            // The exact cell walk (surface_hit.h) from a hair above the sample: a ray a little above the
            // horizon clears the relief, one a little below it does not (when the horizon is resolved,
            // at or above 2 degrees).
            const auto blocked = [&](double tan_elevation) {
                const double e = std::atan(tan_elevation);
                const Direction up{std::cos(e) * std::cos(phi), std::cos(e) * std::sin(phi), -std::sin(e)};
                return std::isfinite(first_surface_hit(field, 16.0, Ray{i + 0.5, j + 0.5, d0 - 1e-7 * 16, up}));
            };
            EXPECT_FALSE(blocked(std::max(exact, min_tan) * 1.001 + 1e-6)) << "sample " << i << ", " << j << " azimuth " << phi;
            if (exact > min_tan * 1.01) {
                EXPECT_TRUE(blocked(exact * 0.999 - 1e-6)) << "sample " << i << ", " << j << " azimuth " << phi;
                ++resolved;
            }
        }
    }
    EXPECT_GT(resolved, 50);
}

TEST(HorizonMap, AlongEveryStoredAzimuthItAnswersAsTheTracersVisibilityTest) {
    std::mt19937 rng(5);
    int compared = 0, hidden = 0;
    for (const auto& [field, wrap] : fields()) {
        BakeOptions bake;
        bake.slices = 8;
        bake.depth_texels = 16;
        const Volume volume = bake_volume(field, bake);
        const ReliefTracer tracer(volume, field);
        const HorizonMap horizon = bake_horizon_map(field, {.sectors = 8, .min_elevation_deg = 2});
        std::uniform_real_distribution<double> elevation_of(radians(2.5), radians(80));
        for (int j = 0; j < field.height(); j += 3)
            for (int i = 0; i < field.width(); i += 2)
                for (int s = 0; s < horizon.sectors(); ++s) {
                    const double e = elevation_of(rng), phi = horizon.azimuth_of(s);
                    const Direction up{std::cos(e) * std::cos(phi), std::cos(e) * std::sin(phi), -std::sin(e)};
                    const double stored = horizon.tan_horizon(i, j, s);
                    if (std::abs(std::tan(e) - stored) < 1e-4 * (1 + stored)) continue;  // a tie at the horizon
                    const HorizonQuery q = horizon.query(up);
                    ASSERT_TRUE(q.answerable);
                    const bool traced = tracer.visible(i + 0.5, j + 0.5, field.sample(i, j), up);
                    EXPECT_EQ(horizon.visible(i, j, q).value(), traced)
                        << "sample " << i << ", " << j << " azimuth " << s << " elevation " << degrees(e);
                    ++compared;
                    hidden += !traced;
                }
    }
    EXPECT_GT(compared, 1000);
    EXPECT_GT(hidden, compared / 20) << "the maps must hide a fair share of the directions for the test to mean anything";
}

TEST(HorizonMap, BelowItsMinimumElevationItOnlyAnswersHidden) {
    // Sample (1, 0) has a horizon of tan 3 degrees at azimuth 0; the rest 0.
    std::vector<float> values(16, 0.0f);
    values[1] = float(std::tan(radians(3)));
    const HorizonMap horizon(2, 2, 4, radians(5), WrapMode::Repeat, values);
    const auto toward = [](double elevation_deg) {
        return Direction{std::cos(radians(elevation_deg)), 0, -std::sin(radians(elevation_deg))};
    };
    EXPECT_FALSE(horizon.query(toward(4)).answerable);
    EXPECT_EQ(horizon.visible(1, 0, horizon.query(toward(2))), std::optional<bool>(false));  // under a known horizon
    EXPECT_EQ(horizon.visible(1, 0, horizon.query(toward(4))), std::nullopt);                // above it, but too low to tell
    EXPECT_EQ(horizon.visible(0, 0, horizon.query(toward(4))), std::nullopt);
    EXPECT_EQ(horizon.visible(1, 0, horizon.query(toward(6))), std::optional<bool>(true));
    EXPECT_EQ(horizon.visible(1, 0, horizon.query({0, 0, 1})), std::nullopt);  // downward
    EXPECT_TRUE(horizon.visible(0, 0, horizon.query({0, 0, -1})).value());
    EXPECT_THROW(HorizonMap(2, 2, 4, radians(5), WrapMode::Repeat, std::vector<float>(15, 0.0f)), std::invalid_argument);
    EXPECT_THROW(HorizonMap(2, 2, 4, radians(5), WrapMode::Repeat, std::vector<float>(16, -1.0f)), std::invalid_argument);
}

}  // namespace
}  // namespace reliefdf
