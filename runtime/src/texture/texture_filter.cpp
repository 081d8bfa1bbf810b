// Filtered texture lookups (texture_filter.h).
#include "reliefdf/runtime/texture/texture_filter.h"

#include <algorithm>
#include <cmath>

namespace reliefdf {
namespace {

struct Eigen2 {
    double major2, minor2;        ///< eigenvalues, major2 >= minor2 >= 0
    double cos_theta, sin_theta;  ///< the major axis' direction
};

/// Eigen-decomposition of the symmetric 2x2 matrix [[a, b], [b, c]].
Eigen2 eigen_symmetric(double a, double b, double c) {
    const double mean = 0.5 * (a + c), half_diff = 0.5 * (a - c);
    const double radius = std::hypot(half_diff, b);
    const double theta = 0.5 * std::atan2(2.0 * b, a - c);
    return {mean + radius, std::max(0.0, mean - radius), std::cos(theta), std::sin(theta)};
}

/// Level-0 texel-space covariance of a footprint: Σ = J J^T with J's columns the derivatives.
FootprintEllipse covariance_of(const MipPyramid& pyramid, TexCoord dx, TexCoord dy) {
    const double w = pyramid.level(0).width(), h = pyramid.level(0).height();
    const double ux = dx.s * w, vx = dx.t * h, uy = dy.s * w, vy = dy.t * h;
    FootprintEllipse e;
    e.suu = ux * ux + uy * uy;
    e.suv = ux * vx + uy * vy;
    e.svv = vx * vx + vy * vy;
    return e;
}

/// The weight of one texel at ellipse-frame offset (du, dv) with quadratic form q_form < 1.
struct WeightEvaluator {
    PixelWeight method;
    double cos_theta, sin_theta, inv_a, inv_b;  ///< the level ellipse's frame, for the 2D weight map

    double operator()(double q_form, double du, double dv) const {
        switch (method) {
            case PixelWeight::Exp: return GaussianPixelWeight::exact(q_form);
            case PixelWeight::Power8: return GaussianPixelWeight::power8(q_form);
            case PixelWeight::QuadraticFormTable: return GaussianPixelWeight::from_table(q_form);
            case PixelWeight::WeightMap2D: {
                const double p = (du * cos_theta + dv * sin_theta) * inv_a;
                const double q = (dv * cos_theta - du * sin_theta) * inv_b;
                return GaussianPixelWeight::from_weight_map(std::clamp(p, -0.999999, 0.999999),
                                                            std::clamp(q, -0.999999, 0.999999));
            }
        }
        return 0;
    }
};

Rgb normalised(const WeightedSum& sum) {
    const double k = 1.0 / sum.weight;
    return {float(sum.r * k), float(sum.g * k), float(sum.b * k)};
}

Rgb lerp(Rgb a, Rgb b, double f) { return a * float(1 - f) + b * float(f); }

/// The OpenGL level of detail: log2 of the longer derivative in level-0 texels.
double isotropic_lod(const MipPyramid& pyramid, TexCoord dx, TexCoord dy) {
    const double w = pyramid.level(0).width(), h = pyramid.level(0).height();
    const double rho = std::max(std::hypot(dx.s * w, dx.t * h), std::hypot(dy.s * w, dy.t * h));
    if (!std::isfinite(rho)) return pyramid.levels() - 1;
    return rho > 1 ? std::min(std::log2(rho), double(pyramid.levels() - 1)) : 0.0;
}

}  // namespace

std::optional<TextureFilter> parse_texture_filter(std::string_view text) {
    if (text == "nearest") return TextureFilter::Nearest;
    if (text == "bilinear") return TextureFilter::Bilinear;
    if (text == "trilinear") return TextureFilter::Trilinear;
    if (text == "ewa") return TextureFilter::EWA;
    return std::nullopt;
}

std::string_view to_string(TextureFilter filter) {
    switch (filter) {
        case TextureFilter::Nearest: return "nearest";
        case TextureFilter::Bilinear: return "bilinear";
        case TextureFilter::Trilinear: return "trilinear";
        case TextureFilter::EWA: return "ewa";
    }
    return "?";
}

FootprintEllipse footprint_ellipse(const MipPyramid& pyramid, TexCoord dst_dx, TexCoord dst_dy, double max_anisotropy,
                                   double pixel_sigma) {
    const double cutoff = 2 * pixel_sigma;  // the ellipse of a 2σ screen circle
    FootprintEllipse e = covariance_of(pyramid, {dst_dx.s * cutoff, dst_dx.t * cutoff}, {dst_dy.s * cutoff, dst_dy.t * cutoff});
    const double top = pyramid.levels() - 1;
    if (!std::isfinite(e.suu) || !std::isfinite(e.suv) || !std::isfinite(e.svv)) {
        const double side = std::exp2(top);
        return {side * side, 0, side * side, side, side, top};
    }
    Eigen2 axes = eigen_symmetric(e.suu, e.suv, e.svv);
    // Lengthen the minor axis (along the minor eigenvector, so the major axis keeps its length and
    // direction) until the ellipse is at most max_anisotropy times longer than wide.
    const double min_minor2 = axes.major2 / (max_anisotropy * max_anisotropy);
    if (axes.minor2 < min_minor2) {
        const double grow = min_minor2 - axes.minor2;
        const double mx = -axes.sin_theta, my = axes.cos_theta;  // the minor axis' direction
        e.suu += grow * mx * mx;
        e.suv += grow * mx * my;
        e.svv += grow * my * my;
        axes.minor2 = min_minor2;
    }
    e.major = std::sqrt(axes.major2);
    e.minor = std::sqrt(axes.minor2);
    e.lod = e.minor > 1 ? std::min(std::log2(e.minor), top) : 0.0;
    return e;
}

WeightedSum ewa_sum(const MipPyramid& pyramid, int l, TexCoord st, const FootprintEllipse& ellipse, PixelWeight weight,
                    const TexelMask& mask) {
    const ColorImage& level = pyramid.level(l);
    const double w = level.width(), h = level.height();
    const double sx = w / pyramid.level(0).width(), sy = h / pyramid.level(0).height();
    double suu = ellipse.suu * sx * sx + 1, suv = ellipse.suv * sx * sy, svv = ellipse.svv * sy * sy + 1;
    // A footprint wider than twice the level covers whole periods of it: shrink it to that width (and
    // widen it by the reconstruction filter again, so that it still holds a texel in every direction).
    const double widest = 2 * std::max(w, h);
    if (const double extent2 = std::max(suu, svv); extent2 > widest * widest) {
        const double k = widest * widest / extent2;
        suu = suu * k + 1, suv *= k, svv = svv * k + 1;
    }
    const double det = suu * svv - suv * suv;
    const double iuu = svv / det, iuv = -suv / det, ivv = suu / det;  // Σ_l^-1
    WeightEvaluator evaluate{weight, 1, 0, 1, 1};
    if (weight == PixelWeight::WeightMap2D) {
        const Eigen2 axes = eigen_symmetric(suu, suv, svv);
        evaluate = {weight, axes.cos_theta, axes.sin_theta, 1 / std::sqrt(axes.major2), 1 / std::sqrt(axes.minor2)};
    }
    // The centre in level texel indices; the bounding box of [U V] Σ^-1 [U V]^T < 1 is ±sqrt(Σ_uu), ±sqrt(Σ_vv).
    const double cu = st.s * w - 0.5, cv = st.t * h - 0.5;
    const double ru = std::sqrt(suu), rv = std::sqrt(svv);
    const long i0 = long(std::ceil(cu - ru)), i1 = long(std::floor(cu + ru));
    const long j0 = long(std::ceil(cv - rv)), j1 = long(std::floor(cv + rv));
    WeightedSum sum;
    for (long j = j0; j <= j1; ++j) {
        const double dv = double(j) - cv;
        for (long i = i0; i <= i1; ++i) {
            const double du = double(i) - cu;
            const double q_form = iuu * du * du + 2 * iuv * du * dv + ivv * dv * dv;
            if (!(q_form < 1)) continue;
            if (mask && !mask({(double(i) + 0.5) / w, (double(j) + 0.5) / h})) continue;
            const double k = evaluate(q_form, du, dv);
            if (!(k > 0)) continue;
            const Rgb& c = pyramid.texel(l, i, j);
            sum.r += k * c.r, sum.g += k * c.g, sum.b += k * c.b, sum.weight += k;
            sum.texels += k > 0;
        }
    }
    return sum;
}

Rgb filter_texture(const MipPyramid& pyramid, TexCoord st, TexCoord dst_dx, TexCoord dst_dy,
                   const TextureFilterOptions& options) {
    switch (options.filter) {
        case TextureFilter::Nearest: return pyramid.nearest(0, st);
        case TextureFilter::Bilinear: return pyramid.bilinear(0, st);
        case TextureFilter::Trilinear: {
            const double lod = isotropic_lod(pyramid, dst_dx, dst_dy);
            const int l = int(lod);
            if (l + 1 >= pyramid.levels()) return pyramid.bilinear(l, st);
            return lerp(pyramid.bilinear(l, st), pyramid.bilinear(l + 1, st), lod - l);
        }
        case TextureFilter::EWA: {
            const FootprintEllipse e = footprint_ellipse(pyramid, dst_dx, dst_dy, options.max_anisotropy, options.pixel_sigma);
            const int l = int(e.lod);
            const Rgb fine = normalised(ewa_sum(pyramid, l, st, e, options.weight));
            if (l + 1 >= pyramid.levels() || e.lod == l) return fine;
            return lerp(fine, normalised(ewa_sum(pyramid, l + 1, st, e, options.weight)), e.lod - l);
        }
    }
    return {};
}

Rgb filter_texture_masked(const MipPyramid& pyramid, TexCoord st, TexCoord dst_dx, TexCoord dst_dy,
                          const TextureFilterOptions& options, const TexelMask& mask, int masked_levels) {
    const FootprintEllipse e = footprint_ellipse(pyramid, dst_dx, dst_dy, options.max_anisotropy, options.pixel_sigma);
    const int l = int(e.lod);
    static const TexelMask keep_all;
    const WeightedSum fine = ewa_sum(pyramid, l, st, e, options.weight, l < masked_levels ? mask : keep_all);
    const bool blend = l + 1 < pyramid.levels() && e.lod != l;
    const WeightedSum coarse =
        blend ? ewa_sum(pyramid, l + 1, st, e, options.weight, l + 1 < masked_levels ? mask : keep_all) : WeightedSum{};
    if (fine.weight > 0 && coarse.weight > 0) return lerp(normalised(fine), normalised(coarse), e.lod - l);
    if (fine.weight > 0) return normalised(fine);
    if (coarse.weight > 0) return normalised(coarse);
    return pyramid.bilinear(0, st);
}

}  // namespace reliefdf
