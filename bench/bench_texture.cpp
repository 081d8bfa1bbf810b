// reliefdf_bench_texture: the runtime's texture filters (texture/texture_filter.h) on the flat tiled
// plane seen by TileCamera, against OpenImageIO's TextureSystem on the same texture, the same texture
// coordinates and the same derivatives, and against a supersampled reference. Three Markdown tables:
//
//   1. Weights: the four evaluations of the Gaussian pixel weight (pixel_weight.h): their error
//      against exp(-2 Q), EWA lookups per second with each, and the frame's PSNR against EWA with
//      the exact weight.
//   2. Speed: filtered lookups per second, one thread, ours (nearest, bilinear, trilinear, EWA) and
//      OpenImageIO's texture() (trilinear; anisotropic, 16), timed alternately in the same run.
//   3. Quality: PSNR and SSIM of every filter's frame against the reference, per view and texture.
//
// Usage: reliefdf_bench_texture [--data DIR] [--size N] [--spp N] [--repeat K] [--seed S]
//                               [--speed-texture NAME] [--write-frames DIR]
//
// See bench/README.md ("Texture filters") for what is measured and how.
#include <CLI/CLI.hpp>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/oiioversion.h>
#include <OpenImageIO/texture.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bench_support.h"
#include "reliefdf/eval/image_metrics.h"
#include "reliefdf/runtime/angles.h"
#include "reliefdf/image/color_image_loader.h"
#include "reliefdf/runtime/texture/mip_pyramid.h"
#include "reliefdf/runtime/texture/pixel_weight.h"
#include "reliefdf/runtime/texture/texture_filter.h"
#include "reliefdf/runtime/tile_camera.h"

namespace {

using reliefdf::ColorImage;
using reliefdf::MipPyramid;
using reliefdf::PixelWeight;
using reliefdf::Rgb;
using reliefdf::TexCoord;
using reliefdf::TextureFilter;

constexpr int kTileTexels = 256;  // the camera's tile; the textures are 256² as well
constexpr std::array<double, 3> kElevationsDeg{15, 30, 60};
constexpr double kAzimuthDeg = 30, kFovDeg = 60, kDistanceTiles = 1.2;
constexpr std::array<const char*, 3> kTextures{"checker", "bricks", "text"};

static_assert(sizeof(Rgb) == 3 * sizeof(float), "Rgb is three packed floats (OpenImageIO reads it as such)");

// ---------------------------------------------------------------------------------------------
// Views

/// One pixel's lookup: texture-space point (reduced to [0, 1), which every filter treats as the
/// same point under periodic wrap) and the analytic derivatives, texture units per pixel.
struct Lookup {
    TexCoord st, dx, dy;
    std::uint32_t pixel;  // py * size + px
};

struct View {
    double elevation_deg = 0;
    int size = 0;  // the frame's side, pixels
    reliefdf::RationalLinearMap map;
    std::vector<Lookup> lookups;       // the ground pixels in raster order
    std::vector<std::uint8_t> ground;  // size * size, 1 where the pixel centre sees the plane
};

std::vector<View> make_views(int size) {
    std::vector<View> views;
    for (const double elevation : kElevationsDeg) {
        View v;
        v.elevation_deg = elevation;
        v.size = size;
        const reliefdf::TileCamera camera(kTileTexels, kTileTexels, reliefdf::radians(elevation), reliefdf::radians(kAzimuthDeg),
                                          reliefdf::radians(kFovDeg), kDistanceTiles);
        v.map = camera.screen_to_top_plane(size, size);
        v.ground.assign(std::size_t(size) * std::size_t(size), 0);
        for (int py = 0; py < size; ++py)
            for (int px = 0; px < size; ++px) {
                const double x = px + 0.5, y = py + 0.5;
                if (!(v.map.denominator(x, y) > 0)) continue;  // at or above the horizon: sky
                const reliefdf::TopPlanePoint p = v.map.evaluate(x, y);
                const reliefdf::ScreenDerivatives d = v.map.jacobian(x, y);
                const double s = p.x / kTileTexels, t = p.y / kTileTexels;
                const std::uint32_t pixel = std::uint32_t(py) * std::uint32_t(size) + std::uint32_t(px);
                v.lookups.push_back({{s - std::floor(s), t - std::floor(t)},
                                     {d.ux / kTileTexels, d.vx / kTileTexels},
                                     {d.uy / kTileTexels, d.vy / kTileTexels},
                                     pixel});
                v.ground[pixel] = 1;
            }
        views.push_back(std::move(v));
    }
    return views;
}

using Frame = std::vector<Rgb>;  // size * size; sky pixels stay black and are never compared

// ---------------------------------------------------------------------------------------------
// The reference: N rooks per pixel, each sample mapped exactly and looked up bilinearly on level 0

/// The box-filtered pixels of `view` for each pyramid: per pixel the mean over `spp` sub-pixel
/// samples that see the plane (samples above the horizon are left out; only ground pixels are
/// compared). The samples are N rooks: x strata k/spp, y strata a random permutation, jittered
/// inside, from a std::mt19937_64 seeded per row (seed, row), so that no pixel depends on the
/// threads. Every pyramid sees the same samples.
std::vector<Frame> reference_frames(const std::vector<const MipPyramid*>& pyramids, const View& view, int size, int spp,
                                    std::uint64_t seed) {
    std::vector<Frame> frames(pyramids.size(), Frame(std::size_t(size) * std::size_t(size)));
    tbb::parallel_for(tbb::blocked_range<int>(0, size), [&](const tbb::blocked_range<int>& rows) {
        std::vector<int> strata(static_cast<std::size_t>(spp));
        std::vector<std::array<double, 3>> sums(pyramids.size());
        std::uniform_real_distribution<double> jitter(0, 1);
        for (int py = rows.begin(); py < rows.end(); ++py) {
            std::seed_seq row_seed{std::uint32_t(seed), std::uint32_t(seed >> 32), std::uint32_t(py)};
            std::mt19937_64 random(row_seed);
            for (int px = 0; px < size; ++px) {
                const std::size_t pixel = std::size_t(py) * std::size_t(size) + std::size_t(px);
                if (!view.ground[pixel]) continue;
                std::iota(strata.begin(), strata.end(), 0);
                std::shuffle(strata.begin(), strata.end(), random);
                std::fill(sums.begin(), sums.end(), std::array<double, 3>{});
                int n = 0;
                for (int k = 0; k < spp; ++k) {
                    const double x = px + (k + jitter(random)) / spp, y = py + (strata[std::size_t(k)] + jitter(random)) / spp;
                    if (!(view.map.denominator(x, y) > 0)) continue;
                    const reliefdf::TopPlanePoint p = view.map.evaluate(x, y);
                    for (std::size_t t = 0; t < pyramids.size(); ++t) {
                        const Rgb c = pyramids[t]->bilinear(0, {p.x / kTileTexels, p.y / kTileTexels});
                        sums[t][0] += c.r, sums[t][1] += c.g, sums[t][2] += c.b;
                    }
                    ++n;
                }
                for (std::size_t t = 0; t < pyramids.size(); ++t)
                    frames[t][pixel] = {float(sums[t][0] / n), float(sums[t][1] / n), float(sums[t][2] / n)};
            }
        }
    });
    return frames;
}

// ---------------------------------------------------------------------------------------------
// The filters

enum class Method { Nearest,
                    Bilinear,
                    Trilinear,
                    EwaExp,
                    EwaPower8,
                    EwaTable,
                    EwaWeightMap,
                    OiioTrilinear,
                    OiioAniso };
constexpr std::array<Method, 9> kAllMethods{Method::Nearest, Method::Bilinear, Method::Trilinear,
                                            Method::EwaExp, Method::EwaPower8, Method::EwaTable,
                                            Method::EwaWeightMap, Method::OiioTrilinear, Method::OiioAniso};

const char* method_name(Method m) {
    switch (m) {
        case Method::Nearest: return "nearest";
        case Method::Bilinear: return "bilinear";
        case Method::Trilinear: return "trilinear";
        case Method::EwaExp: return "EWA (exp)";
        case Method::EwaPower8: return "EWA (power8)";
        case Method::EwaTable: return "EWA (table)";
        case Method::EwaWeightMap: return "EWA (weight-map)";
        case Method::OiioTrilinear: return "OIIO trilinear";
        case Method::OiioAniso: return "OIIO aniso 16";
    }
    return "?";
}

/// One texture: our pyramid and OpenImageIO's texture file of the same linear pixels.
struct Texture {
    std::string name;
    MipPyramid pyramid;
    OIIO::ustring tx_path;
    OIIO::TextureSystem::TextureHandle* handle = nullptr;
};

/// What the OpenImageIO lookups share: the system, its per-thread data and the two option sets.
struct Oiio {
    OIIO::TextureSystem* system = nullptr;
    OIIO::TextureSystem::Perthread* thread = nullptr;
    OIIO::TextureOpt trilinear, aniso;
    bool failed = false;      // any texture() call returned false
    bool transposed = false;  // the derivative-convention check: pass (dsdx, dsdy, dtdx, dtdy) instead
};

/// Every ground pixel of every view through `filter`, into `frames`; returns the seconds taken.
template <class Filter>
double run_frames(const std::vector<View>& views, std::vector<Frame>& frames, Filter&& filter) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t v = 0; v < views.size(); ++v) {
        Rgb* out = frames[v].data();
        for (const Lookup& l : views[v].lookups) out[l.pixel] = filter(l);
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double render(Method method, const Texture& tex, Oiio& oiio, const std::vector<View>& views, std::vector<Frame>& frames) {
    const MipPyramid& pyr = tex.pyramid;
    auto ours = [&](TextureFilter filter, PixelWeight weight) {
        const reliefdf::TextureFilterOptions options{.filter = filter, .max_anisotropy = 16, .weight = weight};
        return run_frames(views, frames, [&](const Lookup& l) { return reliefdf::filter_texture(pyr, l.st, l.dx, l.dy, options); });
    };
    auto theirs = [&](OIIO::TextureOpt& opt) {
        bool ok = true;
        const double seconds = run_frames(views, frames, [&](const Lookup& l) {
            Rgb c;
            const float dtdx = float(oiio.transposed ? l.dy.s : l.dx.t), dsdy = float(oiio.transposed ? l.dx.t : l.dy.s);
            ok &= oiio.system->texture(tex.handle, oiio.thread, opt, float(l.st.s), float(l.st.t), float(l.dx.s), dtdx, dsdy,
                                       float(l.dy.t), 3, &c.r);
            return c;
        });
        if (!ok) oiio.failed = true;
        return seconds;
    };
    switch (method) {
        case Method::Nearest: return ours(TextureFilter::Nearest, PixelWeight::Exp);
        case Method::Bilinear: return ours(TextureFilter::Bilinear, PixelWeight::Exp);
        case Method::Trilinear: return ours(TextureFilter::Trilinear, PixelWeight::Exp);
        case Method::EwaExp: return ours(TextureFilter::EWA, PixelWeight::Exp);
        case Method::EwaPower8: return ours(TextureFilter::EWA, PixelWeight::Power8);
        case Method::EwaTable: return ours(TextureFilter::EWA, PixelWeight::QuadraticFormTable);
        case Method::EwaWeightMap: return ours(TextureFilter::EWA, PixelWeight::WeightMap2D);
        case Method::OiioTrilinear: return theirs(oiio.trilinear);
        case Method::OiioAniso: return theirs(oiio.aniso);
    }
    return 0;
}

/// EWA (default weight) with both derivatives multiplied by `scale`: a narrower (< 1) or wider pixel
/// model, to see how much of EWA's error is its blur.
void render_ewa_scaled(const Texture& tex, double scale, const std::vector<View>& views, std::vector<Frame>& frames) {
    run_frames(views, frames, [&](const Lookup& l) {
        return reliefdf::filter_texture(tex.pyramid, l.st, {l.dx.s * scale, l.dx.t * scale}, {l.dy.s * scale, l.dy.t * scale});
    });
}

// ---------------------------------------------------------------------------------------------
// Metrics

bool finite(const Rgb& c) { return std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b); }

/// A frame as the image metrics take it: linear RGB, three doubles a pixel.
std::vector<double> metric_values(const Frame& f) {
    std::vector<double> values;
    values.reserve(3 * f.size());
    for (const Rgb& c : f) values.insert(values.end(), {double(c.r), double(c.g), double(c.b)});
    return values;
}

/// How the bench compares two frames of `view` (reliefdf/eval/image_metrics.h): over the ground pixels
/// (`mask`), a non-finite value as 0, SSIM on the sRGB-encoded luminance with the windows clipped at
/// the frame's edges and the sky (Gaussian window sigma 1.5, truncated at radius 5, K1 0.01, K2 0.03).
reliefdf::eval::ImageMetricOptions ground_options(std::span<const std::uint8_t> mask) {
    return {.mask = mask,
            .non_finite = reliefdf::eval::NonFinite::Zero,
            .luminance = reliefdf::eval::SsimLuminance::Srgb,
            .windows = reliefdf::eval::SsimWindows::Clipped};
}

/// The squared errors over the ground pixels and the three channels, values clamped to [0, 1] (a
/// non-finite value counts as 0). `skip_where_non_finite`, if given: leave out the pixels where that
/// frame is not finite.
reliefdf::eval::SquaredError squared_error(const View& view, const Frame& a, const Frame& b,
                                           const Frame* skip_where_non_finite = nullptr) {
    std::vector<std::uint8_t> mask = view.ground;
    if (skip_where_non_finite)
        for (const Lookup& l : view.lookups) mask[l.pixel] = finite((*skip_where_non_finite)[l.pixel]);
    const std::vector<double> x = metric_values(a), y = metric_values(b);
    return reliefdf::eval::squared_error({view.size, view.size, 3, x}, {view.size, view.size, 3, y}, ground_options(mask));
}

double psnr(const View& view, const Frame& a, const Frame& b, const Frame* skip_where_non_finite = nullptr) {
    return squared_error(view, a, b, skip_where_non_finite).psnr();
}

/// Gaussian-window SSIM (Wang et al. 2004) on the sRGB-encoded Rec. 709 luminance of the clamped
/// linear colour, masked: the window's statistics use the ground pixels only (weights
/// renormalised), and the mean is over the ground pixels.
double ssim(const View& view, const Frame& a, const Frame& b) {
    const std::vector<double> x = metric_values(a), y = metric_values(b);
    return reliefdf::eval::ssim({view.size, view.size, 3, x}, {view.size, view.size, 3, y}, ground_options(view.ground));
}

std::size_t non_finite_pixels(const View& view, const Frame& f) {
    std::size_t bad = 0;
    for (const Lookup& l : view.lookups) bad += !finite(f[l.pixel]);
    return bad;
}

/// Largest |weight - exp(-2 Q)| of a weight evaluation: Q swept densely over [0, 1), or for the 2D
/// map (p, q) over a dense grid of the unit disc (Q = p² + q²).
double weight_error(PixelWeight w) {
    using reliefdf::GaussianPixelWeight;
    double worst = 0;
    if (w == PixelWeight::WeightMap2D) {
        constexpr int kSteps = 4096;
        for (int j = 0; j < kSteps; ++j)
            for (int i = 0; i < kSteps; ++i) {
                const double p = (i + 0.5) * 2.0 / kSteps - 1, q = (j + 0.5) * 2.0 / kSteps - 1, q_form = p * p + q * q;
                if (q_form >= 1) continue;
                worst = std::max(worst, std::abs(GaussianPixelWeight::from_weight_map(p, q) - GaussianPixelWeight::exact(q_form)));
            }
        return worst;
    }
    constexpr int kSteps = 1 << 22;
    for (int k = 0; k < kSteps; ++k) {
        const double q_form = double(k) / kSteps;
        const double value = w == PixelWeight::Exp      ? GaussianPixelWeight::exact(q_form)
                             : w == PixelWeight::Power8 ? GaussianPixelWeight::power8(q_form)
                                                        : double(GaussianPixelWeight::from_table(q_form));
        worst = std::max(worst, std::abs(value - GaussianPixelWeight::exact(q_form)));
    }
    return worst;
}

// ---------------------------------------------------------------------------------------------
// OpenImageIO

OIIO::ImageBuf to_image_buf(const ColorImage& image) {
    OIIO::ImageSpec spec(image.width(), image.height(), 3, OIIO::TypeDesc::FLOAT);
    spec.attribute("oiio:ColorSpace", "linear");
    OIIO::ImageBuf buf(spec);
    if (!buf.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, image.pixels().data()))
        throw std::runtime_error("OpenImageIO set_pixels: " + buf.geterror());
    return buf;
}

/// Writes `pyramid`'s level 0 as a float, periodic, MIP-mapped .tx file (make_texture's default
/// 2x downsampling, which on power-of-two sides is our 2x2 box) and returns the largest difference
/// of any texel of any level from our pyramid.
double make_tx(const MipPyramid& pyramid, const std::string& path) {
    OIIO::ImageSpec config;
    config.format = OIIO::TypeDesc::FLOAT;
    config.attribute("wrapmodes", "periodic,periodic");
    config.attribute("compression", "none");
    if (!OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, to_image_buf(pyramid.level(0)), path, config))
        throw std::runtime_error("OpenImageIO make_texture " + path + ": " + OIIO::geterror());
    double worst = 0;
    for (int l = 0; l < pyramid.levels(); ++l) {
        OIIO::ImageBuf level(path, 0, l);
        if (!level.read(0, l, true, OIIO::TypeDesc::FLOAT))
            throw std::runtime_error("OpenImageIO reading level " + std::to_string(l) + " of " + path + ": " + level.geterror());
        const ColorImage& ours = pyramid.level(l);
        if (level.spec().width != ours.width() || level.spec().height != ours.height() || level.nchannels() != 3)
            throw std::runtime_error("OpenImageIO level " + std::to_string(l) + " of " + path + " has another shape");
        std::vector<Rgb> pixels(ours.pixels().size());
        if (!level.get_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, pixels.data()))
            throw std::runtime_error("OpenImageIO get_pixels: " + level.geterror());
        for (std::size_t i = 0; i < pixels.size(); ++i) {
            const Rgb &a = pixels[i], &b = ours.pixels()[i];
            worst = std::max({worst, double(std::abs(a.r - b.r)), double(std::abs(a.g - b.g)), double(std::abs(a.b - b.b))});
        }
    }
    return worst;
}

// ---------------------------------------------------------------------------------------------
// The header

std::string compiler() {
#if defined(__clang__)
    return "clang " __clang_version__;
#elif defined(__GNUC__)
    return "gcc " __VERSION__;
#else
    return "unknown compiler";
#endif
}

std::string format_number(double x, const char* format = "%.2f") {
    if (std::isinf(x)) return "∞";
    char buf[64];
    std::snprintf(buf, sizeof buf, format, x);
    return buf;
}

std::string rate(double lookups, double seconds) { return format_number(lookups / seconds * 1e-6, "%.2f M/s"); }

// ---------------------------------------------------------------------------------------------
// The run: what the tables share

/// The system's memory, its per-thread data and the two option sets of the OpenImageIO lookups.
void set_up(Oiio& oiio) {
    oiio.system->attribute("max_memory_MB", 4096.0f);
    oiio.thread = oiio.system->get_perthread_info();
    for (OIIO::TextureOpt* opt : {&oiio.trilinear, &oiio.aniso}) {
        opt->swrap = opt->twrap = OIIO::TextureOpt::WrapPeriodic;
        opt->interpmode = OIIO::TextureOpt::InterpBilinear;
    }
    oiio.trilinear.mipmode = OIIO::TextureOpt::MipModeTrilinear;
    oiio.aniso.mipmode = OIIO::TextureOpt::MipModeAniso;
    oiio.aniso.anisotropic = 16;
}

/// The three colour textures of `data_dir`: our pyramids, and OpenImageIO's .tx files of them in
/// `tmp_dir` with their handles; `worst_level_difference` is raised to make_tx's largest difference.
/// Throws std::runtime_error (or the loader's reliefdf::Error) for a texture it cannot use.
std::vector<Texture> load_textures(const std::string& data_dir, const std::filesystem::path& tmp_dir, Oiio& oiio,
                                   double& worst_level_difference) {
    std::vector<Texture> textures;
    for (const char* name : kTextures) {
        const std::filesystem::path png = std::filesystem::path(data_dir) / (std::string(name) + "_color.png");
        MipPyramid pyramid(reliefdf::load_color_image(png), reliefdf::WrapMode::Repeat);
        if (pyramid.level(0).width() != kTileTexels || pyramid.level(0).height() != kTileTexels)
            throw std::runtime_error(png.string() + " is not 256x256");
        const std::string tx = (tmp_dir / (std::string(name) + ".tx")).string();
        worst_level_difference = std::max(worst_level_difference, make_tx(pyramid, tx));
        Texture t{name, std::move(pyramid), OIIO::ustring(tx), nullptr};
        t.handle = oiio.system->get_texture_handle(t.tx_path, oiio.thread);
        if (t.handle == nullptr) throw std::runtime_error("OpenImageIO get_texture_handle " + tx + ": " + oiio.system->geterror());
        textures.push_back(std::move(t));
    }
    return textures;
}

/// What every table's header says: the command line, the machine, the load average at the start
/// and now.
struct RunInfo {
    std::string command, machine, load_at_start;
    void table_header(const char* title) const {
        std::printf("\n### %s\n\nCommand: `%s`  \nMachine: %s; load average %s at start, %s now\n\n", title, command.c_str(),
                    machine.c_str(), load_at_start.c_str(), reliefdf::bench::load_average().c_str());
    }
};

std::vector<Frame> new_frames(const std::vector<View>& views, int size) {
    return std::vector<Frame>(views.size(), Frame(std::size_t(size) * std::size_t(size)));
}

std::size_t method_index(Method m) { return std::size_t(std::find(kAllMethods.begin(), kAllMethods.end(), m) - kAllMethods.begin()); }

/// The timed passes: the fastest of `repeat` passes of each method over the speed texture.
struct Timings {
    std::string texture;  ///< the speed texture's name
    int repeat = 0;
    double lookups_per_pass = 0;  ///< the ground pixels of the three views
    std::array<double, kAllMethods.size()> best{};
    double seconds = 0;  ///< the run's time up to the end of the timed passes
    double best_of(Method m) const { return best[method_index(m)]; }
};

/// Every method alternately, one thread, on the speed texture, after one warm-up pass each (OIIO's
/// tiles, our tables).
Timings time_lookups(const Texture& timed, Oiio& oiio, const std::vector<View>& views, int size, int repeat,
                     std::chrono::steady_clock::time_point started) {
    Timings t;
    t.texture = timed.name;
    t.repeat = repeat;
    for (const View& v : views) t.lookups_per_pass += double(v.lookups.size());
    std::vector<Frame> scratch = new_frames(views, size);
    for (const Method m : kAllMethods) render(m, timed, oiio, views, scratch);  // warm-up: OIIO's tiles, our tables
    t.best.fill(std::numeric_limits<double>::infinity());
    for (int k = 0; k < repeat; ++k)
        for (std::size_t m = 0; m < kAllMethods.size(); ++m) t.best[m] = std::min(t.best[m], render(kAllMethods[m], timed, oiio, views, scratch));
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return t;
}

/// Every method's frames of every texture, and the references.
struct Frames {
    std::vector<std::vector<std::vector<Frame>>> filtered;  ///< [texture][method][view]
    std::vector<std::vector<Frame>> references;             ///< [texture][view]
    const std::vector<Frame>& of(std::size_t t, Method m) const { return filtered[t][method_index(m)]; }
};

Frames render_all(const std::vector<Texture>& textures, Oiio& oiio, const std::vector<View>& views, int size, int spp,
                  std::uint64_t seed) {
    Frames f;
    f.filtered.resize(textures.size());
    f.references.resize(textures.size());
    for (std::size_t t = 0; t < textures.size(); ++t) {
        for (const Method m : kAllMethods) {
            f.filtered[t].push_back(new_frames(views, size));
            render(m, textures[t], oiio, views, f.filtered[t].back());
        }
    }
    std::vector<const MipPyramid*> pyramids;
    for (const Texture& t : textures) pyramids.push_back(&t.pyramid);
    for (const View& v : views) {
        std::vector<Frame> per_texture = reference_frames(pyramids, v, size, spp, seed);
        for (std::size_t t = 0; t < textures.size(); ++t) f.references[t].push_back(std::move(per_texture[t]));
    }
    return f;
}

// ---------------------------------------------------------------------------------------------
// The tables

/// The views and how every filter is fed, before the tables.
void print_setup(int size, const std::vector<View>& views, double worst_level_difference) {
    std::printf("# reliefdf_bench_texture\n\n");
    std::printf(
        "Views: the flat tiled plane (no relief) under TileCamera over a %dx%d-texel tile, %dx%d frame, field of view "
        "%g°, distance %g tiles, azimuth %g°, elevations 15°, 30°, 60° (",
        kTileTexels, kTileTexels, size, size, kFovDeg, kDistanceTiles, kAzimuthDeg);
    for (std::size_t v = 0; v < views.size(); ++v)
        std::printf("%s%zu", v ? ", " : "", views[v].lookups.size());
    std::printf(
        " ground pixels; sky pixels are skipped). Per pixel: st = evaluate(px + 0.5, py + 0.5) / 256 reduced to "
        "[0, 1), derivatives = jacobian / 256; the same values go to every filter. OpenImageIO: TextureSystem "
        "texture() with a texture handle, float .tx made by make_texture from our level 0, its MIP levels within %.2g "
        "of ours, WrapPeriodic, InterpBilinear, conservative_filter at its default (on).\n",
        worst_level_difference);
    std::fflush(stdout);
}

/// Table 1: the four evaluations of the Gaussian pixel weight: their error against exp(-2 Q), EWA
/// lookups per second with each, and the PSNR of each one's frames against EWA with the exact weight.
void print_pixel_weight_table(const RunInfo& run, const std::vector<Texture>& textures, const std::vector<View>& views,
                              const Frames& frames, const Timings& timings) {
    const double lookups_per_pass = timings.lookups_per_pass;
    const auto best_of = [&](Method m) { return timings.best_of(m); };
    run.table_header("1. The Gaussian pixel weight, four ways (EWA)");
    std::printf("| weight | max abs error vs exp(-2Q) | EWA lookups/s (1 thread, %s) | PSNR vs EWA exp, dB: checker | bricks | text |\n",
                timings.texture.c_str());
    std::printf("|---|---|---|---|---|---|\n");
    const std::array<std::pair<PixelWeight, Method>, 4> weights{{{PixelWeight::Exp, Method::EwaExp},
                                                                 {PixelWeight::Power8, Method::EwaPower8},
                                                                 {PixelWeight::QuadraticFormTable, Method::EwaTable},
                                                                 {PixelWeight::WeightMap2D, Method::EwaWeightMap}}};
    std::array<double, weights.size()> errors{}, worst_psnr{};
    for (std::size_t w = 0; w < weights.size(); ++w) {
        const auto& [weight, method] = weights[w];
        errors[w] = weight_error(weight);
        worst_psnr[w] = std::numeric_limits<double>::infinity();
        std::printf("| %s | %s | %s |", std::string(reliefdf::to_string(weight)).c_str(), format_number(errors[w], "%.2e").c_str(),
                    rate(lookups_per_pass, best_of(method)).c_str());
        for (std::size_t t = 0; t < textures.size(); ++t) {
            reliefdf::eval::SquaredError e;
            for (std::size_t v = 0; v < views.size(); ++v) e += squared_error(views[v], frames.of(t, method)[v], frames.of(t, Method::EwaExp)[v]);
            std::printf(" %s |", format_number(e.psnr()).c_str());
            worst_psnr[w] = std::min(worst_psnr[w], e.psnr());
        }
        std::printf("\n");
    }
    std::printf(
        "\nError: Q swept over [0, 1) in 2^22 steps; weight-map over a 4096² grid of the unit disc in (p, q). "
        "Lookups/s: all %.0f ground pixels of the three views, min of %d passes. PSNR: pooled over the three views, "
        "linear RGB clamped to [0, 1].\n",
        lookups_per_pass, timings.repeat);
    std::array<std::size_t, weights.size()> by_speed{};
    std::iota(by_speed.begin(), by_speed.end(), 0);
    std::sort(by_speed.begin(), by_speed.end(), [&](std::size_t a, std::size_t b) { return best_of(weights[a].second) < best_of(weights[b].second); });
    std::printf("\nFastest first:");
    for (std::size_t k = 0; k < by_speed.size(); ++k) {
        const std::size_t w = by_speed[k];
        std::printf("%s %s %s (%.2f× exp", k ? ";" : "", std::string(reliefdf::to_string(weights[w].first)).c_str(),
                    rate(lookups_per_pass, best_of(weights[w].second)).c_str(), best_of(Method::EwaExp) / best_of(weights[w].second));
        if (weights[w].first != PixelWeight::Exp) std::printf("; error %.1e, PSNR vs exp ≥ %.1f dB", errors[w], worst_psnr[w]);
        std::printf(")");
    }
    std::printf(".\n");
}

/// Table 2: filtered lookups per second, one thread, ours against OpenImageIO's.
void print_lookup_speed_table(const RunInfo& run, const Timings& timings) {
    const double lookups_per_pass = timings.lookups_per_pass;
    const auto best_of = [&](Method m) { return timings.best_of(m); };
    run.table_header("2. Filtered lookups per second, one thread");
    std::printf("| filter | lookups/s | ns/lookup |\n|---|---|---|\n");
    for (const Method m : {Method::Nearest, Method::Bilinear, Method::Trilinear, Method::EwaTable, Method::OiioTrilinear, Method::OiioAniso})
        std::printf("| %s | %s | %.1f |\n", method_name(m), rate(lookups_per_pass, best_of(m)).c_str(), best_of(m) / lookups_per_pass * 1e9);
    std::printf(
        "\nRatios ours/OIIO (lookups/s): trilinear %.2f, EWA (default weight, table) vs OIIO aniso %.2f, EWA vs OIIO "
        "trilinear %.2f. Texture %s, the %.0f ground pixels of the three views per pass, min of %d passes, all methods "
        "alternating in the same run after one warm-up pass each (%.1f s).\n",
        best_of(Method::OiioTrilinear) / best_of(Method::Trilinear), best_of(Method::OiioAniso) / best_of(Method::EwaTable),
        best_of(Method::OiioTrilinear) / best_of(Method::EwaTable), timings.texture.c_str(), lookups_per_pass, timings.repeat,
        timings.seconds);
}

/// The filters tables 3a and 3b compare with the reference.
constexpr std::array<Method, 6> kCompared{Method::Nearest, Method::Bilinear, Method::Trilinear, Method::EwaTable, Method::OiioTrilinear,
                                          Method::OiioAniso};

/// Table 3a: every filter's PSNR against the supersampled reference, per view and texture.
void print_psnr_table(const RunInfo& run, const std::vector<Texture>& textures, const std::vector<View>& views, const Frames& frames,
                      double lookups_per_pass, int spp, std::uint64_t seed) {
    const auto& compared = kCompared;
    run.table_header("3a. PSNR (dB) against the supersampled reference");
    std::printf("| elevation | texture | nearest | bilinear | trilinear | EWA | OIIO trilinear | OIIO aniso | EWA − trilinear | EWA − OIIO aniso |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    int met_trilinear = 0, met_oiio = 0, cases = 0;
    std::array<std::size_t, compared.size()> non_finite{};
    for (std::size_t v = 0; v < views.size(); ++v)
        for (std::size_t t = 0; t < textures.size(); ++t) {
            std::array<double, compared.size()> p{};
            for (std::size_t c = 0; c < compared.size(); ++c) {
                p[c] = psnr(views[v], frames.of(t, compared[c])[v], frames.references[t][v]);
                non_finite[c] += non_finite_pixels(views[v], frames.of(t, compared[c])[v]);
            }
            std::printf("| %g° | %s |", views[v].elevation_deg, textures[t].name.c_str());
            for (const double x : p) std::printf(" %s |", format_number(x).c_str());
            const double vs_tri = p[3] - p[2], vs_oiio = p[3] - p[5];
            std::printf(" %+.2f |  %+.2f |\n", vs_tri, vs_oiio);
            ++cases, met_trilinear += vs_tri >= 1, met_oiio += vs_oiio >= 0;
        }
    std::printf("\nEWA ≥ trilinear + 1 dB in %d of %d views; EWA ≥ OIIO anisotropic in %d of %d.\n\n", met_trilinear,
                cases, met_oiio, cases);
    std::printf("Non-finite filtered pixels over the nine frames (counted as black):");
    for (std::size_t c = 0; c < compared.size(); ++c) std::printf("%s %s %zu", c ? "," : "", method_name(compared[c]), non_finite[c]);
    std::printf(
        " (of %.0f).\n\nPSNR over the ground pixels, linear RGB clamped to [0, 1]. Reference: %d "
        "N-rooks samples per pixel (x strata k/%d, y strata a random permutation, jittered; seed %llu), each mapped by "
        "evaluate() and looked up with pyramid.bilinear(0, st), box-averaged over the samples below the horizon. EWA "
        "is the default weight (table).\n",
        lookups_per_pass * double(textures.size()), spp, spp, static_cast<unsigned long long>(seed));
}

/// Table 3b: every filter's SSIM against the supersampled reference, per view and texture.
void print_ssim_table(const RunInfo& run, const std::vector<Texture>& textures, const std::vector<View>& views, const Frames& frames) {
    run.table_header("3b. SSIM against the supersampled reference");
    std::printf("| elevation | texture | nearest | bilinear | trilinear | EWA | OIIO trilinear | OIIO aniso |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (std::size_t v = 0; v < views.size(); ++v)
        for (std::size_t t = 0; t < textures.size(); ++t) {
            std::printf("| %g° | %s |", views[v].elevation_deg, textures[t].name.c_str());
            for (const Method m : kCompared) std::printf(" %.4f |", ssim(views[v], frames.of(t, m)[v], frames.references[t][v]));
            std::printf("\n");
        }
    std::printf(
        "\nSSIM: Gaussian window (σ 1.5 px, radius 5), K1 0.01, K2 0.03, on the sRGB-encoded Rec. 709 luminance of the "
        "clamped linear colour; window statistics over ground pixels only (weights renormalised), mean over the ground "
        "pixels.\n");
}

/// Table 3c, a diagnostic: the PSNR of EWA with its footprint scaled, to see how much of EWA's error
/// is its blur.
void print_scaled_footprint_table(const RunInfo& run, const std::vector<Texture>& textures, const std::vector<View>& views,
                                  const Frames& frames, int size) {
    run.table_header("3c. Diagnostic: PSNR (dB) of EWA with the footprint scaled");
    constexpr std::array<double, 4> kScales{0.5, 0.58, 0.71, 1.0};
    std::printf("| elevation | texture |");
    for (const double k : kScales) std::printf(" EWA ×%g |", k);
    std::printf(" trilinear | OIIO aniso |\n|---|---|");
    for (std::size_t k = 0; k < kScales.size() + 2; ++k) std::printf("---|");
    std::printf("\n");
    for (std::size_t t = 0; t < textures.size(); ++t) {
        std::vector<std::vector<Frame>> scaled;
        for (const double k : kScales) {
            scaled.push_back(new_frames(views, size));
            render_ewa_scaled(textures[t], k, views, scaled.back());
        }
        for (std::size_t v = 0; v < views.size(); ++v) {
            std::printf("| %g° | %s |", views[v].elevation_deg, textures[t].name.c_str());
            for (const auto& f : scaled) std::printf(" %.2f |", psnr(views[v], f[v], frames.references[t][v]));
            std::printf(" %.2f | %.2f |\n", psnr(views[v], frames.of(t, Method::Trilinear)[v], frames.references[t][v]),
                        psnr(views[v], frames.of(t, Method::OiioAniso)[v], frames.references[t][v]));
        }
    }
    std::printf(
        "\nBoth derivatives multiplied by the scale before filter_texture (default weight, anisotropy 16): the pixel "
        "model's Gaussian (σ ½ pixel at ×1) narrowed. ×0.58 gives it the variance of the reference's 1-pixel box "
        "(1/12 px²), before the level's unit reconstruction variance is added. Non-finite pixels count as black.\n");
}

/// The checks: OpenImageIO's conventions against ours where both must be level-0 bilinear, its
/// derivative order, and the PSNR without the non-finite EWA pixels where there are any.
void print_checks(const std::vector<Texture>& textures, Oiio& oiio, const std::vector<View>& views, const Frames& frames, int size) {
    std::printf("\n### Checks\n\n");
    {
        // Where our trilinear's level of detail is 0 (longest derivative ≤ 1 texel), OIIO's trilinear
        // must read level 0 as well (its filter width is at most ours); both are then the bilinear
        // interpolation of level 0, and differ only in float rounding if s, t and the image's
        // orientation agree.
        double worst = 0, squared = 0;
        std::size_t count = 0;
        for (std::size_t t = 0; t < textures.size(); ++t)
            for (std::size_t v = 0; v < views.size(); ++v)
                for (const Lookup& l : views[v].lookups) {
                    const double rho = std::max(std::hypot(l.dx.s, l.dx.t), std::hypot(l.dy.s, l.dy.t)) * kTileTexels;
                    if (rho > 1) continue;
                    const Rgb &a = frames.of(t, Method::Trilinear)[v][l.pixel], &b = frames.of(t, Method::OiioTrilinear)[v][l.pixel];
                    for (const double d : {a.r - b.r, a.g - b.g, a.b - b.b}) worst = std::max(worst, std::abs(d)), squared += d * d;
                    ++count;
                }
        std::printf(
            "- Magnified pixels (longest derivative ≤ 1 texel; %zu over the three views and textures): OIIO trilinear vs "
            "our trilinear, max abs difference %.3g, PSNR %s dB.\n",
            count, worst, count ? format_number(10 * std::log10(3.0 * double(count) / squared)).c_str() : "n/a");
        // The derivative convention: OIIO takes (dsdx, dtdx, dsdy, dtdy). Passing the Jacobian
        // transposed (dsdx, dsdy, dtdx, dtdy) gives another footprint; the right order must win.
        const std::size_t t = 2, v = 0;  // text at 15°: the most anisotropic footprints
        std::vector<Frame> swapped = new_frames(views, size);
        oiio.transposed = true;
        render(Method::OiioAniso, textures[t], oiio, views, swapped);
        oiio.transposed = false;
        std::printf(
            "- Derivative order (%s, %g°): OIIO aniso with (dsdx, dtdx, dsdy, dtdy) = (ux, vx, uy, vy)/256 %.2f dB, with "
            "the derivatives transposed %.2f dB.\n",
            textures[t].name.c_str(), views[v].elevation_deg, psnr(views[v], frames.of(t, Method::OiioAniso)[v], frames.references[t][v]),
            psnr(views[v], swapped[v], frames.references[t][v]));
    }
    for (std::size_t v = 0; v < views.size(); ++v)
        for (std::size_t t = 0; t < textures.size(); ++t) {
            const Frame& ewa = frames.of(t, Method::EwaTable)[v];
            const Frame& reference = frames.references[t][v];
            if (const std::size_t bad = non_finite_pixels(views[v], ewa); bad > 0)
                std::printf(
                    "- Non-finite EWA pixels, %g° %s: %zu; over the other pixels EWA %.2f dB, trilinear %.2f dB, OIIO aniso "
                    "%.2f dB.\n",
                    views[v].elevation_deg, textures[t].name.c_str(), bad, psnr(views[v], ewa, reference, &ewa),
                    psnr(views[v], frames.of(t, Method::Trilinear)[v], reference, &ewa),
                    psnr(views[v], frames.of(t, Method::OiioAniso)[v], reference, &ewa));
        }
}

/// --write-frames DIR (which must exist): every frame and reference as float EXR,
/// <texture>_<elevation>_<method>.exr.
void write_frames(const std::string& frames_dir, const std::vector<Texture>& textures, const std::vector<View>& views,
                  const Frames& frames, int size) {
    auto write = [&](const Frame& f, const std::string& name) {
        OIIO::ImageSpec spec(size, size, 3, OIIO::TypeDesc::FLOAT);
        OIIO::ImageBuf buf(spec);
        buf.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, f.data());
        const std::string path = (std::filesystem::path(frames_dir) / (name + ".exr")).string();
        if (!buf.write(path)) throw std::runtime_error("writing " + path + ": " + buf.geterror());
    };
    for (std::size_t t = 0; t < textures.size(); ++t)
        for (std::size_t v = 0; v < views.size(); ++v) {
            const std::string stem = textures[t].name + "_" + format_number(views[v].elevation_deg, "%g");
            write(frames.references[t][v], stem + "_reference");
            for (std::size_t m = 0; m < kAllMethods.size(); ++m) {
                std::string name;  // "EWA (weight-map)" -> "ewa_weight_map"
                for (const char c : std::string(method_name(kAllMethods[m])))
                    if (std::isalnum(static_cast<unsigned char>(c))) name += char(std::tolower(static_cast<unsigned char>(c)));
                    else if (!name.empty() && name.back() != '_')
                        name += '_';
                if (!name.empty() && name.back() == '_') name.pop_back();
                write(frames.filtered[t][m][v], stem + "_" + name);
            }
        }
}

}  // namespace

int main(int argc, char** argv) {
    std::string data_dir = "data", speed_texture = "bricks", frames_dir;
    int size = 512, spp = 256, repeat = 5;
    std::uint64_t seed = 1;
    CLI::App app{
        "Texture filters on the flat tiled plane: weights, speed against OpenImageIO, quality against a "
        "supersampled reference",
        "reliefdf_bench_texture"};
    app.add_option("--data", data_dir, "Directory holding checker_color.png, bricks_color.png, text_color.png")->capture_default_str();
    app.add_option("--size", size, "Frame side, pixels")->capture_default_str()->check(CLI::Range(16, 4096));
    app.add_option("--spp", spp, "Reference samples per pixel (N rooks)")->capture_default_str()->check(CLI::Range(1, 4096));
    app.add_option("--repeat", repeat, "Timed passes per method; the minimum is reported")->capture_default_str()->check(CLI::Range(1, 100));
    app.add_option("--seed", seed, "Seed of the reference's sub-pixel positions")->capture_default_str();
    app.add_option("--speed-texture", speed_texture, "Texture the timed passes use")
        ->capture_default_str()
        ->check(CLI::IsMember({"checker", "bricks", "text"}));
    app.add_option("--write-frames", frames_dir, "Also write every frame and reference as float EXR into this directory");
    CLI11_PARSE(app, argc, argv);

    RunInfo run;
    run.command = argv[0];
    for (int i = 1; i < argc; ++i) run.command += std::string(" ") + argv[i];
    run.machine = reliefdf::bench::cpu_model() + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores, " + compiler() +
                  ", OpenImageIO " OIIO_VERSION_STRING;
    const auto started = std::chrono::steady_clock::now();
    run.load_at_start = reliefdf::bench::load_average();

    // Temporary directory for the .tx files.
    std::string tmp_template = (std::filesystem::temp_directory_path() / "reliefdf_bench_texture.XXXXXX").string();
    if (!mkdtemp(tmp_template.data())) {
        std::perror("mkdtemp");
        return 1;
    }
    const std::filesystem::path tmp_dir = tmp_template;
    struct RemoveDir {
        std::filesystem::path dir;
        ~RemoveDir() {
            std::error_code ec;
            std::filesystem::remove_all(dir, ec);
        }
    } remove_tmp{tmp_dir};

    Oiio oiio;
    oiio.system = OIIO::TextureSystem::create(false);
    struct DestroySystem {
        OIIO::TextureSystem* ts;
        ~DestroySystem() { OIIO::TextureSystem::destroy(ts); }
    } destroy_system{oiio.system};
    set_up(oiio);

    std::vector<Texture> textures;
    double worst_level_difference = 0;
    try {
        textures = load_textures(data_dir, tmp_dir, oiio, worst_level_difference);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "reliefdf_bench_texture: %s\n", e.what());
        return 1;
    }
    const std::vector<View> views = make_views(size);
    print_setup(size, views, worst_level_difference);

    const Texture& timed = *std::find_if(textures.begin(), textures.end(), [&](const Texture& t) { return t.name == speed_texture; });
    const Timings timings = time_lookups(timed, oiio, views, size, repeat, started);
    const Frames frames = render_all(textures, oiio, views, size, spp, seed);
    if (oiio.failed) {
        std::fprintf(stderr, "reliefdf_bench_texture: an OpenImageIO texture() call failed: %s\n", oiio.system->geterror().c_str());
        return 1;
    }

    print_pixel_weight_table(run, textures, views, frames, timings);
    print_lookup_speed_table(run, timings);
    print_psnr_table(run, textures, views, frames, timings.lookups_per_pass, spp, seed);
    print_ssim_table(run, textures, views, frames);
    print_scaled_footprint_table(run, textures, views, frames, size);
    print_checks(textures, oiio, views, frames, size);
    if (oiio.failed) {
        std::fprintf(stderr, "reliefdf_bench_texture: an OpenImageIO texture() call failed: %s\n", oiio.system->geterror().c_str());
        return 1;
    }
    if (!frames_dir.empty()) {
        std::filesystem::create_directories(frames_dir);
        try {
            write_frames(frames_dir, textures, views, frames, size);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "reliefdf_bench_texture: %s\n", e.what());
            return 1;
        }
    }
    std::printf("\nTotal run time %.1f s.\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    return 0;
}
