// The renderer (relief_renderer.h): visibility-aware EWA on a scene whose answer is known (a wall
// hides a stripe of the floor: no pixel may show the stripe's colour, while plain EWA does and the
// supersampled reference confirms the stripe is hidden), frames that do not depend on how rows are
// split among threads, and the flat-plane render's texture coordinates against the camera's rays.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/runtime/relief_renderer.h"

namespace reliefdf {
namespace {

constexpr int kSide = 64;
constexpr double kDepth = 16;
constexpr int kWallFirstRow = 30, kWallLastRow = 32;      ///< sample rows at the top of the relief
constexpr int kStripeFirstRow = 33, kStripeLastRow = 38;  ///< texel rows of the blue stripe, behind the wall

/// A floor at depth 16 with a wall three samples thick along x (rows 30-32 at depth 0), repeated.
HeightField wall_field() {
    std::vector<float> depth(std::size_t(kSide) * kSide, float(kDepth));
    for (int j = kWallFirstRow; j <= kWallLastRow; ++j)
        for (int i = 0; i < kSide; ++i) depth[std::size_t(j) * kSide + std::size_t(i)] = 0;
    return HeightField(kSide, kSide, std::move(depth), WrapMode::Repeat);
}

/// Red, with a blue stripe over the floor just behind the wall (seen from lower y).
ColorImage stripe_texture() {
    std::vector<Rgb> pixels(std::size_t(kSide) * kSide, Rgb{1, 0, 0});
    for (int j = kStripeFirstRow; j <= kStripeLastRow; ++j)
        for (int i = 0; i < kSide; ++i) pixels[std::size_t(j) * kSide + std::size_t(i)] = Rgb{0, 0, 1};
    return ColorImage(kSide, kSide, std::move(pixels));
}

struct WallScene {
    HeightField field = wall_field();
    Volume volume;
    std::unique_ptr<ReliefTracer> tracer;
    MipPyramid pyramid{stripe_texture(), WrapMode::Repeat};

    WallScene() {
        BakeOptions bake;
        bake.slices = 16;
        bake.depth_texels = kDepth;
        volume = bake_volume(field, bake);
        tracer = std::make_unique<ReliefTracer>(volume, field);
    }

    /// A grazing view across the wall, from lower y toward higher y: the wall's shadow in view
    /// direction reaches kDepth / tan(20 degrees), about 44 texels, far past the stripe's 6.
    RenderOptions view(RenderFilter filter, int spp = 0) const {
        RenderOptions o;
        o.width = 96;
        o.height = 64;
        o.elevation_deg = 20;
        o.azimuth_deg = 90;
        o.fov_deg = 40;
        o.filter = filter;
        o.trace.variant = TraceVariant::Donnelly;
        o.spp = spp;
        return o;
    }

    std::vector<Rgb> render(const RenderOptions& options) const {
        ReliefRenderer renderer(*tracer, field, &pyramid, options);
        renderer.trace_rows(0, renderer.height());
        renderer.shade_rows(0, renderer.height());
        return renderer.colours();
    }
};

/// The largest blue of any pixel that shows the relief (the background is a dark blue-grey).
float max_blue(const std::vector<Rgb>& colours) {
    float blue = 0;
    for (const Rgb& c : colours)
        if (!(c == ReliefRenderer::kBackground)) blue = std::max(blue, c.b);
    return blue;
}

TEST(ReliefRenderer, VisibilityAwareEwaLetsNoColourOfAStripeTheWallHidesIntoAnyPixel) {
    const WallScene scene;
    // The reference (every sub-pixel ray intersected exactly) sees no blue: the stripe is hidden.
    EXPECT_EQ(max_blue(scene.render(scene.view(RenderFilter::Bilinear, 16))), 0);
    // Plain EWA pulls the hidden stripe into the pixels on the wall's top edge.
    const float plain = max_blue(scene.render(scene.view(RenderFilter::EWA)));
    EXPECT_GT(plain, 0.02f);
    RecordProperty("plain_ewa_max_blue", std::to_string(plain));
    // Visibility-aware EWA leaves every hidden texel out.
    EXPECT_EQ(max_blue(scene.render(scene.view(RenderFilter::EWAVisibility))), 0);
}

TEST(ReliefRenderer, FramesDoNotDependOnHowRowsAreSplit) {
    const WallScene scene;
    for (const RenderFilter filter : {RenderFilter::Trilinear, RenderFilter::EWAVisibility}) {
        RenderOptions options = scene.view(filter);
        options.footprint = FootprintSource::NeighbourHits;
        const std::vector<Rgb> whole = scene.render(options);
        ReliefRenderer split(*scene.tracer, scene.field, &scene.pyramid, options);
        for (int row = split.height() - 1; row >= 0; row -= 5) split.trace_rows(std::max(0, row - 4), row + 1);
        for (int row = 0; row < split.height(); row += 3) split.shade_rows(row, std::min(split.height(), row + 3));
        EXPECT_TRUE(split.colours() == whole) << to_string(filter);
    }
    const RenderOptions reference = scene.view(RenderFilter::Bilinear, 4);
    ReliefRenderer split(*scene.tracer, scene.field, &scene.pyramid, reference);
    for (int row = split.height() - 1; row >= 0; --row) split.shade_rows(row, row + 1);
    EXPECT_TRUE(split.colours() == scene.render(reference));
}

// trace_all (pass 1 by a batch tracer, as `render --gpu` runs the GLSL one) with the C++ tracer's own
// batch gives trace_rows' frame: the same fetches, and colours within rounding (its hits take their
// depth from the surface), shadows and hidden texels included.
TEST(ReliefRenderer, ABatchTracerGivesTheFrameOfTheRowByRowTrace) {
    const WallScene scene;
    RenderOptions options = scene.view(RenderFilter::EWAVisibility);
    options.shadows = true;
    ReliefRenderer rows(*scene.tracer, scene.field, &scene.pyramid, options), batch(*scene.tracer, scene.field, &scene.pyramid, options);
    rows.trace_rows(0, rows.height());
    rows.shade_rows(0, rows.height());
    int batches = 0;
    batch.trace_all([&](std::span<const std::pair<double, double>> entries, std::span<const Direction> dirs, const TraceOptions& o,
                        std::span<TraceHit> hits) {
        ++batches;
        scene.tracer->trace_batch(entries, dirs, o, hits);
    });
    batch.shade_rows(0, batch.height());
    EXPECT_EQ(batches, 1);
    EXPECT_TRUE(batch.fetches() == rows.fetches());
    float worst = 0;
    for (std::size_t i = 0; i < rows.colours().size(); ++i)
        worst = std::max({worst, std::abs(rows.colours()[i].r - batch.colours()[i].r), std::abs(rows.colours()[i].g - batch.colours()[i].g),
                          std::abs(rows.colours()[i].b - batch.colours()[i].b)});
    EXPECT_LE(worst, 1e-6f);
}

TEST(ReliefRenderer, WithoutParallaxEveryPixelIsTexturedWhereItsCameraRayEntersTheTopPlane) {
    // A texture whose colour encodes the texel: nearest lookups return the texel the entry lies in.
    const WallScene scene;
    std::vector<Rgb> pixels(std::size_t(kSide) * kSide);
    for (int j = 0; j < kSide; ++j)
        for (int i = 0; i < kSide; ++i) pixels[std::size_t(j) * kSide + std::size_t(i)] = Rgb{float(i), float(j), 1};
    const MipPyramid pyramid(ColorImage(kSide, kSide, std::move(pixels)), WrapMode::Repeat);
    RenderOptions options = scene.view(RenderFilter::Nearest);
    options.parallax = false;
    options.light_elevation_deg = 90;  // shading: a known factor per pixel, divided out below
    ReliefRenderer renderer(*scene.tracer, scene.field, &pyramid, options);
    renderer.trace_rows(0, renderer.height());
    renderer.shade_rows(0, renderer.height());
    const TileCamera camera(kSide, kSide, radians(20), radians(90), radians(40));
    int compared = 0;
    for (int py = 0; py < renderer.height(); ++py)
        for (int px = 0; px < renderer.width(); ++px) {
            const Rgb c = renderer.colours()[std::size_t(py) * std::size_t(renderer.width()) + std::size_t(px)];
            const std::optional<ViewRay> ray = camera.ray_through(px + 0.5, py + 0.5, renderer.width(), renderer.height());
            if (!ray) {
                EXPECT_TRUE(c == ReliefRenderer::kBackground);
                continue;
            }
            const auto wrapped = [](double t) { return double(wrap_periodic(long(std::floor(t)), kSide)); };
            EXPECT_NEAR(c.r / c.b, wrapped(ray->x), 1e-3) << px << ", " << py;
            EXPECT_NEAR(c.g / c.b, wrapped(ray->y), 1e-3) << px << ", " << py;
            ++compared;
        }
    EXPECT_GT(compared, renderer.width() * renderer.height() / 2);
}

TEST(ReliefRenderer, RefusesFramesAndCamerasItCannotRender) {
    const WallScene scene;
    RenderOptions options = scene.view(RenderFilter::EWA);
    options.width = 0;
    EXPECT_THROW(ReliefRenderer(*scene.tracer, scene.field, nullptr, options), std::invalid_argument);
    options = scene.view(RenderFilter::EWA);
    options.elevation_deg = -5;
    EXPECT_THROW(ReliefRenderer(*scene.tracer, scene.field, nullptr, options), std::invalid_argument);
    options = scene.view(RenderFilter::EWA);
    options.spp = -1;
    EXPECT_THROW(ReliefRenderer(*scene.tracer, scene.field, nullptr, options), std::invalid_argument);
}

TEST(ReliefRenderer, FilterNamesRoundTrip) {
    for (const RenderFilter f : {RenderFilter::Nearest, RenderFilter::Bilinear, RenderFilter::Trilinear, RenderFilter::EWA,
                                 RenderFilter::EWAVisibility})
        EXPECT_EQ(parse_render_filter(to_string(f)), f);
    for (const FootprintSource s : {FootprintSource::PlaneJacobian, FootprintSource::NeighbourHits})
        EXPECT_EQ(parse_footprint_source(to_string(s)), s);
}

}  // namespace
}  // namespace reliefdf
