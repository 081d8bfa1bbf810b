#pragma once
/// @file texture_filter.h
/// @brief Filtered lookups of a mip pyramid over a pixel's footprint: nearest, bilinear, trilinear
/// and Heckbert's elliptical weighted average (EWA) with the Gaussian pixel model of Romanyuk &
/// Dudnyk 2017, optionally leaving out texels that relief hides from the viewer (the paper's
/// visibility-aware anisotropic filtering under parallax, NOTES.md item 7).
///
/// The footprint of a pixel is given by the screen derivatives of the texture coordinates,
/// dst_dx = (Ux, Vx) and dst_dy = (Uy, Vy) (texture space per pixel step). Its ellipse is
/// A U^2 + B U V + C V^2 = F with A = Vx^2 + Vy^2, B = -2 (Ux Vx + Uy Vy), C = Ux^2 + Uy^2 and
/// F = (Ux Vy - Uy Vx)^2 (Heckbert 1989, section 3.5.8; the paper prints F with a plus sign, an
/// erratum), i.e. [U V] Σ^-1 [U V]^T = 1 for the footprint covariance Σ = J J^T.
#include <functional>
#include <optional>
#include <string_view>

#include "reliefdf/runtime/texture/mip_pyramid.h"
#include "reliefdf/runtime/texture/pixel_weight.h"

namespace reliefdf {

enum class TextureFilter {
    Nearest,    ///< level 0's nearest texel
    Bilinear,   ///< level 0, bilinear
    Trilinear,  ///< bilinear on the two levels around the OpenGL level of detail, blended
    EWA,        ///< the Gaussian-weighted sum over the footprint ellipse on the two levels around its minor axis
};
std::optional<TextureFilter> parse_texture_filter(std::string_view text);
std::string_view to_string(TextureFilter filter);

struct TextureFilterOptions {
    TextureFilter filter = TextureFilter::EWA;
    /// EWA: the ellipse's major axis is at most this many times its minor axis; a thinner ellipse
    /// gets its minor axis lengthened (which selects a coarser level), bounding the texels per lookup.
    double max_anisotropy = 16;
    /// EWA: how the Gaussian weight is evaluated (bench_texture compares them).
    PixelWeight weight = PixelWeight::QuadraticFormTable;
    /// EWA: σ of the pixel model's Gaussian, pixels; the footprint is cut off at 2σ.
    double pixel_sigma = 0.5;
};

/// A pixel footprint in level-0 texel space, after the anisotropy clamp: the ellipse at which the
/// pixel model's Gaussian is cut off, 2σ pixels around the centre.
struct FootprintEllipse {
    double suu = 0, suv = 0, svv = 0;  ///< Σ = (2σ)^2 J J^T, level-0 texels squared
    double major = 0, minor = 0;       ///< semi-axes (square roots of Σ's eigenvalues), level-0 texels
    double lod = 0;                    ///< log2(minor), in [0, levels - 1]
};

/// The footprint ellipse of derivatives dst_dx, dst_dy (texture space per pixel) on `pyramid`'s
/// level 0, for a pixel Gaussian of `pixel_sigma` pixels. Non-finite derivatives give the coarsest level.
FootprintEllipse footprint_ellipse(const MipPyramid& pyramid, TexCoord dst_dx, TexCoord dst_dy, double max_anisotropy,
                                   double pixel_sigma = 0.5);

/// Which texels an EWA lookup may use: called with each candidate texel's centre in texture space,
/// unwrapped (the tile the lookup's centre lies in, or a neighbour), true to keep the texel.
using TexelMask = std::function<bool(TexCoord texel_centre)>;

/// The Gaussian-weighted EWA sum on one level, before normalisation.
struct WeightedSum {
    double r = 0, g = 0, b = 0, weight = 0;
    int texels = 0;  ///< texels with a non-zero weight that the mask kept
};

/// EWA on level l: every texel whose centre lies inside the footprint ellipse (scaled to level l,
/// and widened by a unit-variance reconstruction Gaussian, Σ_l = S Σ S + I, Heckbert 1989
/// section 4.2.2), weighted by the pixel model's Gaussian (pixel_weight.h). `mask` may be empty.
/// @note A footprint wider than twice the level (only at the coarsest level, for grazing views)
///       is shrunk to that width: it covers whole periods of the texture either way.
WeightedSum ewa_sum(const MipPyramid& pyramid, int l, TexCoord st, const FootprintEllipse& ellipse, PixelWeight weight,
                    const TexelMask& mask = {});

/// The filtered colour of `pyramid` at texture-space point st over the footprint dst_dx, dst_dy.
Rgb filter_texture(const MipPyramid& pyramid, TexCoord st, TexCoord dst_dx, TexCoord dst_dy,
                   const TextureFilterOptions& options = {});

/// EWA as filter_texture, leaving out texels the mask rejects and renormalising over the rest
/// (Romanyuk & Dudnyk 2017, visibility-aware filtering: `mask` says whether the relief point under
/// a texel centre is visible from the viewer). Without any kept texel on either level, the
/// bilinear sample of level 0 at st (the traced hit's own texel). Ignores options.filter.
/// @param masked_levels the mask applies on levels below it only: a coarser texel averages surface
///        points both hidden and visible, which its centre's visibility does not tell apart.
Rgb filter_texture_masked(const MipPyramid& pyramid, TexCoord st, TexCoord dst_dx, TexCoord dst_dy,
                          const TextureFilterOptions& options, const TexelMask& mask, int masked_levels = 1 << 30);

}  // namespace reliefdf
