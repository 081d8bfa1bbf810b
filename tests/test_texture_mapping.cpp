// Perspective-correct texture coordinates (texture/rational_linear_map.h): the rational-linear map of
// TileCamera views against the camera's own rays and against where a ray from the eye meets the
// top plane, the scanline walker's sequential evaluation and iterative forward differences against
// three evaluations, and the analytic Jacobian against central differences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "reliefdf/runtime/angles.h"
#include "reliefdf/runtime/texture/rational_linear_map.h"
#include "reliefdf/runtime/tile_camera.h"

namespace reliefdf {
namespace {

// Every view is of a 64 x 48 tile; the reference entries are of the order of the tile, or more near
// the horizon, so tolerances scale with max(|coordinate|, kTileSide) texels.
constexpr double kTileWidth = 64, kTileHeight = 48, kTileSide = 64;
constexpr int kFrameWidth = 640, kFrameHeight = 360;

struct View {
    double elevation_deg, azimuth_deg;
    double roll_deg = 0;  ///< about the view axis, around the image centre (TileCamera itself never rolls)
};

/// Views from steep to grazing. At 10 degrees up the horizon crosses the frame (the upper rows see
/// the sky); rolled views make the map's d (and both d and e) non-zero, which TileCamera's own map,
/// whose rows are level, never has.
const std::vector<View> kViews = {{45, 30}, {60, 0}, {85, 135}, {25, 250}, {10, 30}, {45, 30, 90}, {30, 200, 30}, {12, 75, -20}};

/// The camera's eye by TileCamera's documented geometry (1.2 times the larger side from the tile
/// centre, `elevation` above the plane, `azimuth` around z): computed here, not taken from the camera.
struct Eye {
    double x, y, z;
};
Eye eye_of(const View& view) {
    const double distance = 1.2 * std::max(kTileWidth, kTileHeight);
    const double el = radians(view.elevation_deg), az = radians(view.azimuth_deg);
    return {kTileWidth / 2 - distance * std::cos(el) * std::cos(az), kTileHeight / 2 - distance * std::cos(el) * std::sin(az),
            -distance * std::sin(el)};
}

TileCamera camera_of(const View& view) {
    return TileCamera(kTileWidth, kTileHeight, radians(view.elevation_deg), radians(view.azimuth_deg));
}

/// Screen point (x, y) of the rolled view is this point of the unrolled one (TileCamera's view of
/// the same frame): the image centre plus the offset from it turned by the roll.
TopPlanePoint unrolled_screen_point(const View& view, double x, double y, int width, int height) {
    const double c = std::cos(radians(view.roll_deg)), s = std::sin(radians(view.roll_deg));
    const double cx = width / 2.0, cy = height / 2.0;
    return {cx + c * (x - cx) - s * (y - cy), cy + s * (x - cx) + c * (y - cy)};
}

/// The rolled view's map: the camera's map after the (affine) roll of the screen, again rational-linear.
RationalLinearMap rolled_map(const View& view, int width, int height) {
    const RationalLinearMap m = camera_of(view).screen_to_top_plane(width, height);
    const double c = std::cos(radians(view.roll_deg)), s = std::sin(radians(view.roll_deg));
    const TopPlanePoint origin = unrolled_screen_point(view, 0, 0, width, height);
    // A linear form a·X + b·Y + k of the unrolled point, written in the rolled screen's x and y.
    auto turn = [&](double a, double b, double k, double& ax, double& by, double& kk) {
        ax = a * c + b * s, by = -a * s + b * c, kk = a * origin.x + b * origin.y + k;
    };
    RationalLinearMap r;
    turn(m.a1, m.b1, m.c1, r.a1, r.b1, r.c1);
    turn(m.a2, m.b2, m.c2, r.a2, r.b2, r.c2);
    turn(m.d, m.e, m.f, r.d, r.e, r.f);
    return r;
}

/// The camera ray through screen point (x, y) of the (possibly rolled) view.
std::optional<ViewRay> ray_of(const View& view, double x, double y, int width, int height) {
    const TopPlanePoint p = unrolled_screen_point(view, x, y, width, height);
    return camera_of(view).ray_through(p.x, p.y, width, height);
}

/// Where the ray from the eye along the camera's direction through (x, y) meets the plane z = 0:
/// eye + t·d with t = −eye_z / d_z, from the direction alone (not from the camera's entry).
std::optional<TopPlanePoint> eye_ray_entry(const View& view, double x, double y, int width, int height) {
    const std::optional<ViewRay> r = ray_of(view, x, y, width, height);
    if (!r) return std::nullopt;
    const Eye eye = eye_of(view);
    const double t = -eye.z / r->d.z;
    return TopPlanePoint{eye.x + t * r->d.x, eye.y + t * r->d.y};
}

/// Float precision at a coordinate of this size: one float ulp-scale step of max(|value|, tile side).
double float_tolerance(double value) { return FLT_EPSILON * std::max(std::abs(value), kTileSide); }

::testing::Message describe(const View& view) {
    return ::testing::Message() << "elevation " << view.elevation_deg << " azimuth " << view.azimuth_deg << " roll " << view.roll_deg;
}

/// For every view of kViews, its map and at every pixel (i, j) of its kFrameWidth x kFrameHeight
/// frame in scanline order: at_pixel(view, map, walker, i, j, compared), the walker standing at the
/// pixel's centre (one walker per row, started at its first pixel and advanced pixel by pixel).
/// at_pixel counts in `compared` the pixels it checked: more than half of every frame must be
/// (the rest see the sky). Stops at the first fatal failure.
template <class AtPixel>
void walk_every_frame(AtPixel&& at_pixel) {
    for (const View& view : kViews) {
        SCOPED_TRACE(describe(view));
        const RationalLinearMap map = rolled_map(view, kFrameWidth, kFrameHeight);
        long compared = 0;
        for (int j = 0; j < kFrameHeight; ++j) {
            ScanlineWalker walker(map, 0.5, j + 0.5);
            for (int i = 0; i < kFrameWidth; ++i, walker.advance()) {
                at_pixel(view, map, std::as_const(walker), i, j, compared);
                if (::testing::Test::HasFatalFailure()) return;
            }
        }
        EXPECT_GT(compared, kFrameWidth * kFrameHeight / 2);
    }
}

TEST(RationalLinearMap, ClosedFormAndWalkerGiveWhereTheRayFromTheEyeMeetsTheTopPlaneOverAWholeFrame) {
    walk_every_frame([](const View& view, const RationalLinearMap& map, const ScanlineWalker& walker, int i, int j, long& compared) {
        const double x = i + 0.5, y = j + 0.5;
        const std::optional<TopPlanePoint> ref = eye_ray_entry(view, x, y, kFrameWidth, kFrameHeight);
        if (!ref) return;  // the sky: no entry to compare (its denominator: TileCamera test below)
        const TopPlanePoint closed = map.evaluate(x, y), walked = walker.point();
        ASSERT_NEAR(closed.x, ref->x, float_tolerance(ref->x)) << "pixel " << i << ", " << j;
        ASSERT_NEAR(closed.y, ref->y, float_tolerance(ref->y)) << "pixel " << i << ", " << j;
        ASSERT_NEAR(walked.x, ref->x, float_tolerance(ref->x)) << "pixel " << i << ", " << j;
        ASSERT_NEAR(walked.y, ref->y, float_tolerance(ref->y)) << "pixel " << i << ", " << j;
        ++compared;
    });
}

TEST(TileCamera, RaysEnterTheTopPlaneWhereItsMapSaysAndMissWhereItsDenominatorIsNotPositive) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> unit(0, 1);
    for (const auto& [width, height] : {std::pair{kFrameWidth, kFrameHeight}, std::pair{360, 640}, std::pair{101, 101}}) {
        for (const double elevation : {45.0, 20.0, 8.0, 3.0}) {
            SCOPED_TRACE(::testing::Message() << width << " x " << height << " at elevation " << elevation);
            const TileCamera camera(kTileWidth, kTileHeight, radians(elevation), radians(30));
            const RationalLinearMap map = camera.screen_to_top_plane(width, height);
            int hits = 0, misses = 0;
            auto check = [&](double x, double y) {
                const std::optional<ViewRay> r = camera.ray_through(x, y, width, height);
                const double q = map.denominator(x, y);
                if (std::abs(q) < 1e-12) return;  // on the horizon: either answer is rounding
                if (!r) {
                    ++misses;
                    ASSERT_LE(q, 0) << "at " << x << ", " << y;
                    return;
                }
                ++hits;
                ASSERT_GT(q, 0) << "at " << x << ", " << y;
                const TopPlanePoint p = map.evaluate(x, y);
                ASSERT_NEAR(p.x, r->x, float_tolerance(r->x)) << "at " << x << ", " << y;
                ASSERT_NEAR(p.y, r->y, float_tolerance(r->y)) << "at " << x << ", " << y;
            };
            for (int j = 0; j < height; ++j)
                for (int i = 0; i < width; ++i) check(i + 0.5, j + 0.5);
            // Fractional screen points anywhere, also beyond the image.
            for (int n = 0; n < 2000; ++n) check((1.4 * unit(rng) - 0.2) * width, (1.4 * unit(rng) - 0.2) * height);
            EXPECT_GT(hits, 0);
            // The camera does not roll, so a row's rays all go down or none do; the top row's point
            // is tan(30 deg)·height/width above the view axis, and the sampled points go 0.2·height higher.
            const double top_edge = std::atan(std::tan(std::numbers::pi / 6) * height / width);
            const double top_sampled = std::atan(1.4 * std::tan(std::numbers::pi / 6) * height / width);
            if (radians(elevation) < top_edge) {
                EXPECT_GT(misses, 0) << "the horizon is in view: the sky must be missed";
            }
            if (radians(elevation) > top_sampled) {
                EXPECT_EQ(misses, 0) << "the sky is not in view";
            }
        }
    }
}

TEST(TileCamera, TheFieldOfViewSpansTheImageWidthWithSquarePixels) {
    // 80 degrees up: even the portrait frame's top edge (45.8 degrees above the view axis) looks down.
    const TileCamera camera(kTileWidth, kTileHeight, radians(80));  // 60-degree field of view
    auto angle = [](const ViewRay& a, const ViewRay& b) {
        return std::acos(a.d.x * b.d.x + a.d.y * b.d.y + a.d.z * b.d.z);
    };
    for (const auto& [width, height] : {std::pair{kFrameWidth, kFrameHeight}, std::pair{360, 640}}) {
        SCOPED_TRACE(::testing::Message() << width << " x " << height);
        const ViewRay left = camera.ray_through(0, height / 2.0, width, height).value();
        const ViewRay right = camera.ray_through(width, height / 2.0, width, height).value();
        const ViewRay top = camera.ray_through(width / 2.0, 0, width, height).value();
        const ViewRay bottom = camera.ray_through(width / 2.0, height, width, height).value();
        EXPECT_NEAR(angle(left, right), std::numbers::pi / 3, 1e-12);
        EXPECT_NEAR(angle(top, bottom), 2 * std::atan(std::tan(std::numbers::pi / 6) * height / width), 1e-12);
        // The image centre looks at the tile centre, whatever the aspect.
        const ViewRay centre = camera.ray_through(width / 2.0, height / 2.0, width, height).value();
        EXPECT_NEAR(centre.x, kTileWidth / 2, 1e-9);
        EXPECT_NEAR(centre.y, kTileHeight / 2, 1e-9);
    }
    // A pixel's ray is the ray through its centre, bit for bit (reliefdf compare's heat maps rely on it).
    for (int py = 0; py < 100; py += 7)
        for (int px = 0; px < 100; px += 7) {
            const ViewRay a = camera.ray(px, py, 100).value(), b = camera.ray_through(px + 0.5, py + 0.5, 100, 100).value();
            ASSERT_EQ(a.x, b.x);
            ASSERT_EQ(a.y, b.y);
            ASSERT_EQ(a.d.x, b.d.x);
            ASSERT_EQ(a.d.y, b.d.y);
            ASSERT_EQ(a.d.z, b.d.z);
        }
}

TEST(TileCamera, ImagesAreUprightAndNotMirrored) {
    // Row 0 looks farthest (the horizon is up), and a point right of the image centre lies to the
    // right of the view direction as seen from above the tile: x right, y down the tile, so that
    // right = (-forward.y, forward.x) in texel space, the orientation of the tile's own image.
    for (const View& view : {View{45, 30}, View{20, 200}, View{70, 300}}) {
        SCOPED_TRACE(::testing::Message() << view.elevation_deg << " up, " << view.azimuth_deg << " around");
        const TileCamera camera = camera_of(view);
        const Eye eye = eye_of(view);
        const ViewRay centre = camera.ray_through(320, 180, kFrameWidth, kFrameHeight).value();
        const ViewRay upper = camera.ray_through(320, 100, kFrameWidth, kFrameHeight).value();
        const ViewRay right = camera.ray_through(400, 180, kFrameWidth, kFrameHeight).value();
        EXPECT_GT(std::hypot(upper.x - eye.x, upper.y - eye.y), std::hypot(centre.x - eye.x, centre.y - eye.y));
        const double fx = centre.x - eye.x, fy = centre.y - eye.y;
        EXPECT_GT((right.x - centre.x) * -fy + (right.y - centre.y) * fx, 0);
    }
}

TEST(ScanlineWalker, IterativeForwardDifferencesEqualThreeEvaluationsOverAWholeFrame) {
    walk_every_frame([](const View&, const RationalLinearMap& map, const ScanlineWalker& walker, int i, int j, long& compared) {
        const double x = i + 0.5, y = j + 0.5;
        // Where the pixel or a neighbour sees the sky the differences are not of the relief.
        if (!(map.denominator(x, y) > 0 && map.denominator(x + 1, y) > 0 && map.denominator(x, y + 1) > 0)) return;
        const ScreenDerivatives direct = forward_differences_direct(map, x, y), walked = walker.differences();
        // Float precision of each difference itself, plus a thousandth of a float step of the
        // coordinates the direct form subtracts (it cancels the digits neighbours share; near
        // the horizon a neighbour is far larger than the pixel's own point).
        const TopPlanePoint p = map.evaluate(x, y), right = map.evaluate(x + 1, y), below = map.evaluate(x, y + 1);
        const double scale = std::max({std::abs(p.x), std::abs(p.y), std::abs(right.x), std::abs(right.y),
                                       std::abs(below.x), std::abs(below.y)});
        auto tol = [&](double difference) { return FLT_EPSILON * std::abs(difference) + 1e-3 * float_tolerance(scale); };
        ASSERT_NEAR(walked.ux, direct.ux, tol(direct.ux)) << "pixel " << i << ", " << j;
        ASSERT_NEAR(walked.vx, direct.vx, tol(direct.vx)) << "pixel " << i << ", " << j;
        ASSERT_NEAR(walked.uy, direct.uy, tol(direct.uy)) << "pixel " << i << ", " << j;
        ASSERT_NEAR(walked.vy, direct.vy, tol(direct.vy)) << "pixel " << i << ", " << j;
        const MappedPixel both = walker.pixel();
        ASSERT_EQ(both.point.x, walker.point().x);
        ASSERT_EQ(both.differences.uy, walked.uy);
        ++compared;
    });
}

TEST(RationalLinearMap, JacobianEqualsACentralDifferenceWithATinyStep) {
    constexpr double h = 1e-4;  // pixels
    for (const View& view : kViews) {
        SCOPED_TRACE(describe(view));
        const RationalLinearMap map = rolled_map(view, kFrameWidth, kFrameHeight);
        for (int j = 0; j < kFrameHeight; j += 3)
            for (int i = 0; i < kFrameWidth; i += 3) {
                const double x = i + 0.5, y = j + 0.5;
                if (!(map.denominator(x, y) > 0.05)) continue;  // near the horizon the step is not tiny enough
                const ScreenDerivatives jac = map.jacobian(x, y);
                const TopPlanePoint xp = map.evaluate(x + h, y), xm = map.evaluate(x - h, y);
                const TopPlanePoint yp = map.evaluate(x, y + h), ym = map.evaluate(x, y - h);
                const ScreenDerivatives central{(xp.x - xm.x) / (2 * h), (xp.y - xm.y) / (2 * h), (yp.x - ym.x) / (2 * h),
                                                (yp.y - ym.y) / (2 * h)};
                // Truncation O(h²) and rounding of about an ulp of the coordinate over 2h: both near
                // 1e-9 of the Jacobian's largest entry here.
                const double scale = std::max({std::abs(jac.ux), std::abs(jac.vx), std::abs(jac.uy), std::abs(jac.vy)});
                const double tol = 1e-7 * scale;
                ASSERT_NEAR(jac.ux, central.ux, tol) << "pixel " << i << ", " << j;
                ASSERT_NEAR(jac.vx, central.vx, tol) << "pixel " << i << ", " << j;
                ASSERT_NEAR(jac.uy, central.uy, tol) << "pixel " << i << ", " << j;
                ASSERT_NEAR(jac.vy, central.vy, tol) << "pixel " << i << ", " << j;
            }
    }
}

}  // namespace
}  // namespace reliefdf
