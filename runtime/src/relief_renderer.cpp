// The relief renderer (relief_renderer.h).
#include "reliefdf/runtime/relief_renderer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "reliefdf/runtime/angles.h"

namespace reliefdf {
namespace {

/// SplitMix64 (Steele, Lea & Flood 2014): the reference's per-pixel random stream, seeded from the
/// pixel and the frame's seed so that no pixel depends on another or on the threads.
class PixelRandom {
public:
    PixelRandom(std::uint64_t seed, int px, int py)
        : state_(seed ^ (std::uint64_t(std::uint32_t(px)) << 32 | std::uint32_t(py)) * 0x9e3779b97f4a7c15ull) {}
    std::uint64_t next() {
        std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    /// Uniform in [0, 1).
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }

private:
    std::uint64_t state_;
};

/// Toward a light `elevation` above the plane from the azimuth a camera at `azimuth` looks from
/// (TileCamera's convention), radians; upward (z < 0).
Direction toward_light(double elevation, double azimuth) {
    return {-std::cos(elevation) * std::cos(azimuth), -std::cos(elevation) * std::sin(azimuth), -std::sin(elevation)};
}

Rgb modulate(Rgb albedo, double shade) { return albedo * float(shade); }

/// The texture filter a render filter runs (visibility-aware EWA is EWA with a mask).
TextureFilter texture_filter_of(RenderFilter filter) {
    switch (filter) {
        case RenderFilter::Nearest: return TextureFilter::Nearest;
        case RenderFilter::Bilinear: return TextureFilter::Bilinear;
        case RenderFilter::Trilinear: return TextureFilter::Trilinear;
        case RenderFilter::EWA:
        case RenderFilter::EWAVisibility: return TextureFilter::EWA;
    }
    return TextureFilter::EWA;
}

}  // namespace

std::optional<RenderFilter> parse_render_filter(std::string_view text) {
    if (text == "ewa-visibility") return RenderFilter::EWAVisibility;
    if (const auto filter = parse_texture_filter(text)) {
        switch (*filter) {
            case TextureFilter::Nearest: return RenderFilter::Nearest;
            case TextureFilter::Bilinear: return RenderFilter::Bilinear;
            case TextureFilter::Trilinear: return RenderFilter::Trilinear;
            case TextureFilter::EWA: return RenderFilter::EWA;
        }
    }
    return std::nullopt;
}

std::string_view to_string(RenderFilter filter) {
    return filter == RenderFilter::EWAVisibility ? "ewa-visibility" : to_string(texture_filter_of(filter));
}

std::optional<FootprintSource> parse_footprint_source(std::string_view text) {
    if (text == "plane") return FootprintSource::PlaneJacobian;
    if (text == "neighbours") return FootprintSource::NeighbourHits;
    return std::nullopt;
}

std::string_view to_string(FootprintSource source) {
    return source == FootprintSource::PlaneJacobian ? "plane" : "neighbours";
}

ReliefRenderer::ReliefRenderer(const ReliefTracer& tracer, const HeightField& surface, const MipPyramid* colour,
                               RenderOptions options)
    : tracer_(tracer),
      surface_(surface),
      colour_(colour),
      options_(options),
      camera_(surface.width(), surface.height(), radians(options.elevation_deg), radians(options.azimuth_deg),
              radians(options.fov_deg), options.distance_tiles),
      screen_map_(camera_.screen_to_top_plane(std::max(1, options.width), std::max(1, options.height))),
      light_(toward_light(radians(options.light_elevation_deg), radians(options.light_azimuth_deg))) {
    if (options.width <= 0 || options.height <= 0 || double(options.width) * options.height > double(1 << 26))
        throw std::invalid_argument("render: frame " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                                    " is empty or has more than 2^26 pixels");
    if (!(options.elevation_deg > 0 && options.elevation_deg <= 90) || !(options.fov_deg > 0 && options.fov_deg < 180) ||
        !(options.distance_tiles > 0) || !std::isfinite(options.azimuth_deg) || !std::isfinite(options.distance_tiles))
        throw std::invalid_argument(
            "render: the camera must look down at the tile (elevation in (0, 90], field of view "
            "in (0, 180), distance > 0)");
    if (options.spp < 0 || options.spp > 65536) throw std::invalid_argument("render: spp must be in [0, 65536]");
    if (options.horizon && (options.horizon->width() != surface.width() || options.horizon->height() != surface.height()))
        throw std::invalid_argument("render: the horizon map's size differs from the surface's");
    options_.texture.filter = texture_filter_of(options.filter);
    if (colour) {
        // Masked levels: those whose texels span at most two height samples.
        const double texels_per_sample = double(colour->level(0).width()) / surface.width();
        masked_levels_ = 2 + std::max(0, int(std::floor(std::log2(std::max(1.0, texels_per_sample)))));
    }
    const std::size_t pixels = std::size_t(options.width) * std::size_t(options.height);
    hits_.resize(pixels);
    colours_.assign(pixels, kBackground);
    fetches_.assign(pixels, -1);
    bound_rays_.assign(std::size_t(options.height), 0);
}

long ReliefRenderer::bound_rays() const { return std::accumulate(bound_rays_.begin(), bound_rays_.end(), 0L); }

std::optional<ViewRay> ReliefRenderer::view_ray(double screen_x, double screen_y) const {
    std::optional<ViewRay> ray = camera_.ray_through(screen_x, screen_y, options_.width, options_.height);
    // A clamp tile is one tile: beyond it there is no relief to draw.
    if (ray && surface_.wrap() == WrapMode::Clamp &&
        (ray->x < 0 || ray->y < 0 || ray->x > surface_.width() || ray->y > surface_.height()))
        return std::nullopt;
    return ray;
}

std::optional<ReliefRenderer::PixelHit> ReliefRenderer::hit_of(const ViewRay& ray, int& fetches, long& bound) const {
    if (!options_.parallax) return PixelHit{true, ray.x, ray.y, 0.0, ray.d};
    const TraceHit hit = tracer_.trace(ray.x, ray.y, ray.d, options_.trace);
    fetches += hit.fetches;
    bound += hit.bound;
    if (!hit.hit) return std::nullopt;
    return PixelHit{true, hit.x, hit.y, hit.z, ray.d};
}

double ReliefRenderer::shading(const PixelHit& hit) const {
    // The smooth normal of the height map: central differences of the surface's depth over one texel.
    const double gx = surface_.depth_at_texel(hit.x + 0.5, hit.y) - surface_.depth_at_texel(hit.x - 0.5, hit.y);
    const double gy = surface_.depth_at_texel(hit.x, hit.y + 0.5) - surface_.depth_at_texel(hit.x, hit.y - 0.5);
    const double length = std::sqrt(gx * gx + gy * gy + 1);
    const double cosine = std::max(0.0, (gx * light_.x + gy * light_.y - light_.z) / length);
    if (cosine == 0) return kAmbient;
    const double z = options_.parallax ? hit.z : surface_.depth_at_texel(hit.x, hit.y);
    // The shadow ray gives up where the view rays do: a point it cannot prove lit is in shadow.
    const bool lit = !options_.shadows || tracer_.visible(hit.x, hit.y, z, light_, ExactWalk::Pyramid, options_.trace.max_travel_depths);
    return kAmbient + (1 - kAmbient) * cosine * (lit ? 1.0 : 0.0);
}

ScreenDerivatives ReliefRenderer::footprint(int px, int py) const {
    const ScreenDerivatives plane = screen_map_.jacobian(px + 0.5, py + 0.5);
    if (options_.footprint == FootprintSource::PlaneJacobian) return plane;
    // Forward differences to the right and lower neighbours (backward at the last column and row), as
    // a GPU's 2x2 quad gives them; the plane's Jacobian where a neighbour has no hit.
    const auto at = [&](int x, int y) -> const PixelHit& { return hits_[std::size_t(y) * std::size_t(options_.width) + std::size_t(x)]; };
    const PixelHit& centre = at(px, py);
    ScreenDerivatives d = plane;
    const int nx = px + 1 < options_.width ? px + 1 : px - 1, ny = py + 1 < options_.height ? py + 1 : py - 1;
    const double sx = nx > px ? 1.0 : -1.0, sy = ny > py ? 1.0 : -1.0;
    if (nx >= 0 && at(nx, py).valid) d.ux = sx * (at(nx, py).x - centre.x), d.vx = sx * (at(nx, py).y - centre.y);
    if (ny >= 0 && at(px, ny).valid) d.uy = sy * (at(px, ny).x - centre.x), d.vy = sy * (at(px, ny).y - centre.y);
    return d;
}

Rgb ReliefRenderer::filtered_albedo(int px, int py) const {
    if (colour_ == nullptr) return {1, 1, 1};
    const PixelHit& hit = hits_[std::size_t(py) * std::size_t(options_.width) + std::size_t(px)];
    const double w = surface_.width(), h = surface_.height();
    const ScreenDerivatives d = footprint(px, py);
    const TexCoord st{hit.x / w, hit.y / h}, dst_dx{d.ux / w, d.vx / h}, dst_dy{d.uy / w, d.vy / h};
    // Without parallax the textured surface is the flat top plane, which hides nothing.
    if (options_.filter != RenderFilter::EWAVisibility || !options_.parallax)
        return filter_texture(*colour_, st, dst_dx, dst_dy, options_.texture);
    const Direction toward_viewer{-hit.d.x, -hit.d.y, -hit.d.z};
    const HorizonQuery query = options_.horizon ? options_.horizon->query(toward_viewer) : HorizonQuery{};
    // (Without a horizon map, or where it cannot tell, the exact trace answers.)
    const TexelMask visible_from_viewer = [&](TexCoord texel) {
        const double x = texel.s * w, y = texel.t * h;
        if (options_.horizon)
            if (const std::optional<bool> seen = options_.horizon->visible(long(std::floor(x)), long(std::floor(y)), query))
                return *seen;
        return tracer_.visible(x, y, surface_.depth_at_texel(x, y), toward_viewer, ExactWalk::Pyramid,
                               options_.trace.max_travel_depths);
    };
    return filter_texture_masked(*colour_, st, dst_dx, dst_dy, options_.texture, visible_from_viewer, masked_levels_);
}

Rgb ReliefRenderer::reference_pixel(int px, int py, int& fetches, long& bound) const {
    // N sub-pixel positions stratified in x and in y (N rooks: one per column stratum and one per row
    // stratum, rows shuffled), each intersected exactly and textured bilinearly from level 0.
    const int n = options_.spp;
    PixelRandom random(options_.seed, px, py);
    std::vector<int> rows(static_cast<std::size_t>(n));
    std::iota(rows.begin(), rows.end(), 0);
    for (int k = n - 1; k > 0; --k) std::swap(rows[std::size_t(k)], rows[std::size_t(random.next() % std::uint64_t(k + 1))]);
    double r = 0, g = 0, b = 0;
    fetches = 0;
    int traced = 0;
    for (int k = 0; k < n; ++k) {
        const double sx = px + (k + random.uniform()) / n, sy = py + (rows[std::size_t(k)] + random.uniform()) / n;
        Rgb c = kBackground;
        if (const std::optional<ViewRay> ray = view_ray(sx, sy)) {
            ++traced;
            if (const std::optional<PixelHit> hit = hit_of(*ray, fetches, bound)) {
                const Rgb albedo = colour_ == nullptr
                                       ? Rgb{1, 1, 1}
                                       : colour_->bilinear(0, {hit->x / surface_.width(), hit->y / surface_.height()});
                c = modulate(albedo, shading(*hit));
            }
        }
        r += c.r, g += c.g, b += c.b;
    }
    if (traced == 0) fetches = -1;
    return {float(r / n), float(g / n), float(b / n)};
}

std::uint64_t ReliefRenderer::frame_bytes(int width, int height) {
    return std::uint64_t(std::max(width, 0)) * std::uint64_t(std::max(height, 0)) * (sizeof(PixelHit) + sizeof(Rgb) + sizeof(int));
}

void ReliefRenderer::trace_rows(int first, int last) {
    if (options_.spp > 0) return;
    for (int py = first; py < last; ++py)
        for (int px = 0; px < options_.width; ++px) {
            const std::size_t i = std::size_t(py) * std::size_t(options_.width) + std::size_t(px);
            const std::optional<ViewRay> ray = view_ray(px + 0.5, py + 0.5);
            if (!ray) continue;
            int fetches = 0;
            if (const std::optional<PixelHit> hit = hit_of(*ray, fetches, bound_rays_[std::size_t(py)])) hits_[i] = *hit;
            fetches_[i] = fetches;
        }
}

void ReliefRenderer::trace_all(const BatchTrace& trace) {
    if (options_.spp > 0) return;
    if (!options_.parallax) {
        trace_rows(0, options_.height);  // nothing to trace: the entries are the hits
        return;
    }
    std::vector<std::size_t> pixels;
    std::vector<std::pair<double, double>> entries;
    std::vector<Direction> dirs;
    for (int py = 0; py < options_.height; ++py)
        for (int px = 0; px < options_.width; ++px)
            if (const std::optional<ViewRay> ray = view_ray(px + 0.5, py + 0.5)) {
                pixels.push_back(std::size_t(py) * std::size_t(options_.width) + std::size_t(px));
                entries.emplace_back(ray->x, ray->y);
                dirs.push_back(ray->d);
            }
    std::vector<TraceHit> hits(pixels.size());
    trace(entries, dirs, options_.trace, hits);
    // As hit_of: the fetches of every traced pixel, a hit where the ray met the relief. A converged
    // hit lies on the surface; a float tracer's depth is off by its rounding (~1e-6 texel), more than
    // the 1e-7 R that visible() lifts its start by, so shadows would darken points below the surface.
    // The depth is taken from the surface at the hit instead.
    for (std::size_t k = 0; k < pixels.size(); ++k) {
        fetches_[pixels[k]] = hits[k].fetches;
        const TraceHit& h = hits[k];
        bound_rays_[pixels[k] / std::size_t(options_.width)] += h.bound;
        if (h.hit) hits_[pixels[k]] = PixelHit{true, h.x, h.y, h.converged ? surface_.depth_at_texel(h.x, h.y) : h.z, dirs[k]};
    }
}

void ReliefRenderer::shade_rows(int first, int last) {
    for (int py = first; py < last; ++py)
        for (int px = 0; px < options_.width; ++px) {
            const std::size_t i = std::size_t(py) * std::size_t(options_.width) + std::size_t(px);
            if (options_.spp > 0) {
                colours_[i] = reference_pixel(px, py, fetches_[i], bound_rays_[std::size_t(py)]);
                continue;
            }
            if (!hits_[i].valid) continue;
            colours_[i] = modulate(filtered_albedo(px, py), shading(hits_[i]));
        }
}

}  // namespace reliefdf
