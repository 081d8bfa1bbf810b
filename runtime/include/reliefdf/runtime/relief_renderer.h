#pragma once
/// @file relief_renderer.h
/// @brief A perspective view of the tiled, relief-mapped plane (what `reliefdf render` draws): each
/// pixel's view ray enters the top plane where the rational-linear screen map puts it
/// (texture/rational_linear_map.h), is traced through the distance map to its exact hit
/// (relief_tracer.h), and textures that hit with a filtered lookup of the colour texture's mip pyramid
/// (texture/texture_filter.h), optionally leaving out texels the relief hides from the viewer
/// (Romanyuk & Dudnyk 2017). Diffuse shading uses the height map's normals; shadows trace toward
/// the light with ReliefTracer::visible. The reference mode averages many exactly intersected
/// sub-pixel rays, each with a bilinear lookup of level 0.
///
/// Coordinate spaces: screen space (pixel (i, j) covers [i, i+1) x [j, j+1), row 0 at the top),
/// texel space of the relief (x, y across the tile's width x height texels, z = depth), texture space
/// of the colour image (s, t) = (x / width, y / height): one copy of the colour image per tile.
///
/// The renderer holds the frame. trace_rows() and shade_rows() may run on disjoint rows from several
/// threads; the result does not depend on how rows are split.
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/horizon_map.h"
#include <functional>
#include <span>
#include <utility>

#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/texture/rational_linear_map.h"
#include "reliefdf/runtime/texture/texture_filter.h"
#include "reliefdf/runtime/tile_camera.h"

namespace reliefdf {

/// The texture filter of a render: texture_filter.h's, plus EWA that leaves out hidden texels.
enum class RenderFilter { Nearest,
                          Bilinear,
                          Trilinear,
                          EWA,
                          EWAVisibility };
std::optional<RenderFilter> parse_render_filter(std::string_view text);
std::string_view to_string(RenderFilter filter);

/// Where a pixel's texture footprint (dst/dx, dst/dy) comes from under parallax.
enum class FootprintSource {
    PlaneJacobian,  ///< the top plane's Jacobian at the pixel (analytic, from the rational-linear map)
    NeighbourHits,  ///< differences of the traced hits of the pixel and its right and lower neighbours (a GPU's 2x2 quads)
};
std::optional<FootprintSource> parse_footprint_source(std::string_view text);
std::string_view to_string(FootprintSource source);

struct RenderOptions {
    int width = 512, height = 512;  ///< pixels
    /// TileCamera's: degrees above the top plane, degrees around the z axis, full horizontal field
    /// of view in degrees, and distance from the tile's centre in tile sizes.
    double elevation_deg = 45, azimuth_deg = 30, fov_deg = 60, distance_tiles = 1.2;
    RenderFilter filter = RenderFilter::EWA;
    TextureFilterOptions texture;  ///< its filter member is set from `filter`
    FootprintSource footprint = FootprintSource::PlaneJacobian;
    TraceOptions trace;    ///< variant and stepping of the view rays; its max_travel_depths also bounds the visibility traces
    bool parallax = true;  ///< false: texture the top plane where the view ray enters it
    /// EWAVisibility: answers each texel's visibility from this horizon map (the texel's nearest height
    /// sample) where it can, else traces (ReliefTracer::visible). Null: traces every texel. Must
    /// outlive the renderer and match the surface's size.
    const HorizonMap* horizon = nullptr;
    double light_elevation_deg = 50, light_azimuth_deg = 120;  ///< direction toward the light
    bool shadows = false;                                      ///< trace toward the light from every shaded point
    int spp = 0;                                               ///< > 0: the reference, with this many stratified sub-pixel rays per pixel
    std::uint64_t seed = 0;                                    ///< the reference's sub-pixel positions
};

class ReliefRenderer {
public:
    /// `colour` may be null (white albedo: shading only). Tracer, surface and pyramid must outlive the
    /// renderer. Throws std::invalid_argument for an empty or oversized frame (more than 2^26 pixels),
    /// a camera that does not look down at the tile, or spp outside [0, 65536].
    ReliefRenderer(const ReliefTracer& tracer, const HeightField& surface, const MipPyramid* colour, RenderOptions options);

    /// The bytes a renderer of a width × height frame holds: its per-pixel hits, colours and fetch
    /// counts (what a caller adds to the volume, texture and output for a memory guard).
    static std::uint64_t frame_bytes(int width, int height);

    int width() const { return options_.width; }
    int height() const { return options_.height; }

    /// Pass 1: traces the view rays of rows [first, last) (nothing in reference mode).
    void trace_rows(int first, int last);
    /// Traces the view rays of one batch: entries, directions and options, into one hit each.
    using BatchTrace = std::function<void(std::span<const std::pair<double, double>> entries, std::span<const Direction> directions,
                                          const TraceOptions& options, std::span<TraceHit> hits)>;
    /// Pass 1 by another tracer (the GLSL one, `render --gpu`): every pixel's view ray in one batch,
    /// in place of trace_rows over all rows. Shading and filtering stay the renderer's own.
    void trace_all(const BatchTrace& trace);
    /// Pass 2, after every row is traced: the colours of rows [first, last).
    void shade_rows(int first, int last);

    /// Linear RGB, row-major; pixels above the horizon (and beyond a clamp tile) hold kBackground.
    const std::vector<Rgb>& colours() const { return colours_; }
    /// Volume fetches of each pixel's view ray (steps plus cells of the exact finish); -1 where no ray
    /// meets the relief. Reference mode: the sum over the pixel's sub-pixel rays.
    const std::vector<int>& fetches() const { return fetches_; }
    /// The view rays (reference mode: sub-pixel rays) whose exact walk gave up at the travel bound
    /// (RenderOptions::trace.max_travel_depths, TraceHit::bound): they have no hit and show
    /// kBackground, as rays that miss the relief do; their fetches are counted in fetches(). Only rays
    /// within atan(1 / max_travel_depths) of the horizon can give up (relief_tracer.h).
    long bound_rays() const;

    static constexpr Rgb kBackground{0.02f, 0.02f, 0.03f};
    static constexpr double kAmbient = 0.2;  ///< share of the albedo lit without the light

private:
    struct PixelHit {
        bool valid = false;
        double x = 0, y = 0, z = 0;  ///< the textured point, texel space
        Direction d;                 ///< the view ray
    };
    std::optional<ViewRay> view_ray(double screen_x, double screen_y) const;
    /// The hit of one view ray (the entry itself without parallax); fetches added to `fetches`, a ray
    /// that gave up at the travel bound to `bound`.
    std::optional<PixelHit> hit_of(const ViewRay& ray, int& fetches, long& bound) const;
    double shading(const PixelHit& hit) const;
    Rgb filtered_albedo(int px, int py) const;
    ScreenDerivatives footprint(int px, int py) const;
    Rgb reference_pixel(int px, int py, int& fetches, long& bound) const;

    const ReliefTracer& tracer_;
    const HeightField& surface_;
    const MipPyramid* colour_;
    RenderOptions options_;
    TileCamera camera_;
    RationalLinearMap screen_map_;
    Direction light_;
    int masked_levels_ = 0;  ///< EWAVisibility masks the levels below it (filter_texture_masked)
    std::vector<PixelHit> hits_;
    std::vector<Rgb> colours_;
    std::vector<int> fetches_;
    std::vector<long> bound_rays_;  ///< per row: each row is traced (and in reference mode shaded) by one thread
};

}  // namespace reliefdf
