// The texture filters (runtime/include/reliefdf/runtime/texture/): each against a brute-force evaluation of
// its own definition over every texel of the infinite tiled plane (the mip pyramid against block
// means of level 0, bilinear against the tent-weighted sum, EWA against a direct sum of exp() weights
// over Heckbert's ellipse built from the A, B, C, F formulas), plus the level selection, the weight
// evaluations and the masked (visibility-aware) EWA.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "reliefdf/runtime/texture/mip_pyramid.h"
#include "reliefdf/runtime/texture/texture_filter.h"

namespace reliefdf {
namespace {

ColorImage random_image(int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<Rgb> pixels(std::size_t(w) * std::size_t(h));
    for (Rgb& p : pixels) p = {u(rng), u(rng), u(rng)};
    return ColorImage(w, h, std::move(pixels));
}

struct Sum {
    double r = 0, g = 0, b = 0, w = 0;
    void add(const Rgb& c, double k) { r += k * c.r, g += k * c.g, b += k * c.b, w += k; }
    Rgb mean() const { return {float(r / w), float(g / w), float(b / w)}; }
};

/// The texel of `image` at any integer index under `wrap`, written out without wrap.h.
const Rgb& texel_of(const ColorImage& image, long i, long j, WrapMode wrap) {
    const auto index = [wrap](long k, long n) {
        if (wrap == WrapMode::Clamp) return std::min(std::max(k, 0L), n - 1);
        return ((k % n) + n) % n;
    };
    return image.at(index(i, image.width()), index(j, image.height()));
}

void expect_near(const Rgb& a, const Rgb& b, double tolerance, const std::string& where) {
    EXPECT_NEAR(a.r, b.r, tolerance) << where;
    EXPECT_NEAR(a.g, b.g, tolerance) << where;
    EXPECT_NEAR(a.b, b.b, tolerance) << where;
}

TEST(MipPyramid, EveryTexelIsTheMeanOfItsBlockOfLevelZero) {
    for (const auto& [w, h] : {std::pair(16, 16), std::pair(32, 4), std::pair(2, 8)}) {
        const ColorImage image = random_image(w, h, 7);
        const MipPyramid pyramid(image, WrapMode::Repeat);
        ASSERT_EQ(pyramid.levels(), 1 + int(std::log2(std::max(w, h))));
        EXPECT_EQ(pyramid.level(pyramid.levels() - 1).width(), 1);
        EXPECT_EQ(pyramid.level(pyramid.levels() - 1).height(), 1);
        for (int l = 0; l < pyramid.levels(); ++l) {
            const ColorImage& level = pyramid.level(l);
            const int bx = w / level.width(), by = h / level.height();
            for (int j = 0; j < level.height(); ++j)
                for (int i = 0; i < level.width(); ++i) {
                    Sum block;
                    for (int y = j * by; y < (j + 1) * by; ++y)
                        for (int x = i * bx; x < (i + 1) * bx; ++x) block.add(image.at(x, y), 1);
                    expect_near(level.at(i, j), block.mean(), 1e-5,
                                std::to_string(w) + "x" + std::to_string(h) + " level " + std::to_string(l));
                }
        }
    }
}

TEST(MipPyramid, RefusesSidesThatAreNotPowersOfTwo) {
    EXPECT_THROW(MipPyramid(random_image(12, 16, 1), WrapMode::Repeat), std::invalid_argument);
    EXPECT_THROW(MipPyramid(random_image(16, 3, 1), WrapMode::Clamp), std::invalid_argument);
    EXPECT_THROW(ColorImage(0, 4, {}), std::invalid_argument);
}

TEST(MipPyramid, NearestAndBilinearAreTheirDefinitionsSummedOverEveryTexel) {
    const ColorImage image = random_image(8, 4, 3);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> coordinate(-1.5, 2.5);
    for (const WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
        const MipPyramid pyramid(image, wrap);
        for (int n = 0; n < 200; ++n) {
            const TexCoord st{coordinate(rng), coordinate(rng)};
            // Bilinear: the tent weight max(0, 1 - |dx|) max(0, 1 - |dy|) of every texel centre of
            // three tiles around the point, texel (i, j) centred at (i + 0.5) / w.
            Sum tent;
            const double x = st.s * 8, y = st.t * 4;
            for (long j = -12; j < 16; ++j)
                for (long i = -24; i < 32; ++i) {
                    const double k = std::max(0.0, 1 - std::abs(x - (i + 0.5))) * std::max(0.0, 1 - std::abs(y - (j + 0.5)));
                    if (k > 0) tent.add(texel_of(image, i, j, wrap), k);
                }
            expect_near(pyramid.bilinear(0, st), tent.mean(), 1e-5, "bilinear");
            expect_near(pyramid.nearest(0, st), texel_of(image, long(std::floor(x)), long(std::floor(y)), wrap), 0, "nearest");
        }
    }
}

TEST(TextureFilter, TrilinearBlendsTheTwoLevelsAroundTheOpenGlLevelOfDetail) {
    const MipPyramid pyramid(random_image(64, 64, 5), WrapMode::Repeat);
    const TexCoord st{0.3, 0.7};
    TextureFilterOptions options;
    options.filter = TextureFilter::Trilinear;
    // rho = longest derivative in level-0 texels: 4 -> level 2 exactly; 6 -> log2(6) between 2 and 3.
    expect_near(filter_texture(pyramid, st, {4.0 / 64, 0}, {0, 1.0 / 64}, options), pyramid.bilinear(2, st), 1e-6, "rho 4");
    const double f = std::log2(6.0) - 2;
    const Rgb a = pyramid.bilinear(2, st), b = pyramid.bilinear(3, st);
    expect_near(filter_texture(pyramid, st, {0, 0}, {3.0 / 64, 3 * std::sqrt(3.0) / 64}, options),
                {float(a.r * (1 - f) + b.r * f), float(a.g * (1 - f) + b.g * f), float(a.b * (1 - f) + b.b * f)}, 1e-5,
                "rho 6");
    // Magnified (rho < 1): level 0.
    expect_near(filter_texture(pyramid, st, {0.1 / 64, 0}, {0, 0.2 / 64}, options), pyramid.bilinear(0, st), 0, "rho 0.2");
}

/// EWA on level l by its definition: Heckbert's ellipse A U^2 + B U V + C V^2 = F from the level's
/// texel-space derivatives, widened by the unit reconstruction filter (A and C plus one, F = AC - B^2/4),
/// and the Gaussian exp(-2 Q) minus its rim value exp(-2), Q = (A U^2 + B U V + C V^2) / F, summed
/// over every texel of every tile within reach.
Rgb ewa_brute_force(const ColorImage& level, TexCoord st, TexCoord dx, TexCoord dy, WrapMode wrap) {
    const double w = level.width(), h = level.height();
    const double ux = dx.s * w, vx = dx.t * h, uy = dy.s * w, vy = dy.t * h;
    const double a = vx * vx + vy * vy + 1, b = -2 * (ux * vx + uy * vy), c = ux * ux + uy * uy + 1;
    const double f = a * c - b * b / 4;
    Sum sum;
    const double cu = st.s * w, cv = st.t * h;
    for (long j = long(cv) - 3 * long(h) - 40; j <= long(cv) + 3 * long(h) + 40; ++j)
        for (long i = long(cu) - 3 * long(w) - 40; i <= long(cu) + 3 * long(w) + 40; ++i) {
            const double du = (i + 0.5) - cu, dv = (j + 0.5) - cv;
            const double q = (a * du * du + b * du * dv + c * dv * dv) / f;
            if (q < 1) sum.add(texel_of(level, i, j, wrap), std::exp(-2 * q) - std::exp(-2.0));
        }
    return sum.mean();
}

TEST(TextureFilter, EwaOnOneLevelIsTheDirectSumOfExpWeightsOverHeckbertsEllipse) {
    const ColorImage image = random_image(32, 16, 9);
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> coordinate(-1.0, 2.0), derivative(-0.25, 0.25);
    for (const WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
        const MipPyramid pyramid(image, wrap);
        for (int n = 0; n < 150; ++n) {
            const TexCoord st{coordinate(rng), coordinate(rng)};
            const TexCoord dx{derivative(rng), derivative(rng)}, dy{derivative(rng), derivative(rng)};
            // The default pixel (σ = 1/2, cut off at one pixel), and a narrower one: its ellipse is the
            // derivatives' scaled by 2σ.
            for (const double sigma : {0.5, 0.3}) {
                FootprintEllipse e = footprint_ellipse(pyramid, dx, dy, 1e9, sigma);  // no anisotropy clamp
                const TexCoord cut_dx{dx.s * 2 * sigma, dx.t * 2 * sigma}, cut_dy{dy.s * 2 * sigma, dy.t * 2 * sigma};
                for (int l = 0; l < 3; ++l) {
                    const WeightedSum sum = ewa_sum(pyramid, l, st, e, PixelWeight::Exp);
                    ASSERT_GT(sum.weight, 0);
                    const Rgb ewa{float(sum.r / sum.weight), float(sum.g / sum.weight), float(sum.b / sum.weight)};
                    expect_near(ewa, ewa_brute_force(pyramid.level(l), st, cut_dx, cut_dy, wrap), 1e-5,
                                "level " + std::to_string(l) + " sample " + std::to_string(n));
                }
            }
        }
    }
}

TEST(TextureFilter, HeckbertsFIsTheSquaredDeterminantOfTheDerivatives) {
    // The erratum of NOTES.md item 2: F = A C - B^2 / 4 = (Ux Vy - Uy Vx)^2, with a minus sign.
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> d(-3, 3);
    for (int n = 0; n < 100; ++n) {
        const double ux = d(rng), vx = d(rng), uy = d(rng), vy = d(rng);
        const double a = vx * vx + vy * vy, b = -2 * (ux * vx + uy * vy), c = ux * ux + uy * uy;
        const double det = ux * vy - uy * vx;
        EXPECT_NEAR(a * c - b * b / 4, det * det, 1e-9 * (1 + det * det));
    }
}

TEST(TextureFilter, EwaSelectsTheLevelOfTheMinorAxisAfterClampingTheAnisotropy) {
    const MipPyramid pyramid(random_image(256, 256, 4), WrapMode::Repeat);
    // Isotropic, 4 texels per pixel: level 2.
    FootprintEllipse e = footprint_ellipse(pyramid, {4.0 / 256, 0}, {0, 4.0 / 256}, 16);
    EXPECT_NEAR(e.minor, 4, 1e-9);
    EXPECT_NEAR(e.lod, 2, 1e-9);
    // 64 x 2 texels, rotated 30 degrees: the minor axis grows to 64 / 16 = 4 (level 2), the major
    // axis keeps its length and direction.
    const double c = std::cos(0.5236), s = std::sin(0.5236);
    e = footprint_ellipse(pyramid, {64 * c / 256, 64 * s / 256}, {-2 * s / 256, 2 * c / 256}, 16);
    EXPECT_NEAR(e.major, 64, 1e-6);
    EXPECT_NEAR(e.minor, 4, 1e-6);
    EXPECT_NEAR(e.lod, 2, 1e-6);
    const double along_major = e.suu * c * c + 2 * e.suv * c * s + e.svv * s * s;
    EXPECT_NEAR(along_major, 64 * 64, 1e-6);
    // The same with a limit of 64: no clamp, level 1.
    EXPECT_NEAR(footprint_ellipse(pyramid, {64 * c / 256, 64 * s / 256}, {-2 * s / 256, 2 * c / 256}, 64).lod, 1, 1e-6);
    // Magnification: level 0. Non-finite derivatives: the coarsest level.
    EXPECT_EQ(footprint_ellipse(pyramid, {0.1 / 256, 0}, {0, 0.1 / 256}, 16).lod, 0);
    EXPECT_EQ(footprint_ellipse(pyramid, {INFINITY, 0}, {0, 0.1}, 16).lod, pyramid.levels() - 1);
}

TEST(TextureFilter, EwaBlendsTheTwoLevelsAroundTheMinorAxisLevel) {
    const MipPyramid pyramid(random_image(64, 64, 8), WrapMode::Repeat);
    const TexCoord st{0.41, 0.13}, dx{5.0 / 64, 1.0 / 64}, dy{-1.0 / 64, 3.0 / 64};
    TextureFilterOptions options;
    options.weight = PixelWeight::Exp;
    const FootprintEllipse e = footprint_ellipse(pyramid, dx, dy, 16);
    const int l = int(e.lod);
    ASSERT_GT(e.lod - l, 0.05);
    const Rgb a = ewa_brute_force(pyramid.level(l), st, dx, dy, WrapMode::Repeat);
    const Rgb b = ewa_brute_force(pyramid.level(l + 1), st, dx, dy, WrapMode::Repeat);
    const double f = e.lod - l;
    expect_near(filter_texture(pyramid, st, dx, dy, options),
                {float(a.r * (1 - f) + b.r * f), float(a.g * (1 - f) + b.g * f), float(a.b * (1 - f) + b.b * f)}, 1e-5, "");
}

TEST(TextureFilter, EveryWeightEvaluationApproximatesTheGaussian) {
    // Per weight: the largest error against exp(-2 Q) - exp(-2) over Q in [0, 1), and the largest
    // change of a filtered colour against EWA with exp() on a random texture.
    for (int k = 0; k < 1000; ++k) {
        const double q = (k + 0.5) / 1000;
        EXPECT_NEAR(GaussianPixelWeight::from_table(q), GaussianPixelWeight::exact(q), 1.01 / GaussianPixelWeight::kTableSize);
        EXPECT_NEAR(GaussianPixelWeight::power8(q), GaussianPixelWeight::exact(q), 0.036);
        const double p = std::sqrt(q) * std::cos(k), r = std::sqrt(q) * std::sin(k);
        EXPECT_NEAR(GaussianPixelWeight::from_weight_map(p, r), GaussianPixelWeight::exact(q),
                    4.1 / GaussianPixelWeight::kWeightMapSize);
    }
    const MipPyramid pyramid(random_image(64, 64, 6), WrapMode::Repeat);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> coordinate(0, 1), derivative(-0.1, 0.1);
    for (int n = 0; n < 100; ++n) {
        const TexCoord st{coordinate(rng), coordinate(rng)}, dx{derivative(rng), derivative(rng)}, dy{derivative(rng), derivative(rng)};
        TextureFilterOptions options;
        options.weight = PixelWeight::Exp;
        const Rgb exact = filter_texture(pyramid, st, dx, dy, options);
        for (const PixelWeight weight : {PixelWeight::Power8, PixelWeight::QuadraticFormTable, PixelWeight::WeightMap2D}) {
            options.weight = weight;
            expect_near(filter_texture(pyramid, st, dx, dy, options), exact, weight == PixelWeight::Power8 ? 0.03 : 0.01,
                        std::string(to_string(weight)));
        }
    }
}

TEST(TextureFilter, MaskedEwaLeavesHiddenTexelsOutAndFallsBackToTheHitsBilinearSample) {
    // Level 0 is red left of s = 0.5 and blue right of it; a mask hiding s > 0.5 must leave no blue.
    std::vector<Rgb> pixels(64 * 64);
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) pixels[std::size_t(j * 64 + i)] = i < 32 ? Rgb{1, 0, 0} : Rgb{0, 0, 1};
    const MipPyramid pyramid(ColorImage(64, 64, std::move(pixels)), WrapMode::Clamp);
    const TexCoord st{0.49, 0.5}, dx{3.0 / 64, 0}, dy{0, 3.0 / 64};
    TextureFilterOptions options;
    const Rgb plain = filter_texture(pyramid, st, dx, dy, options);
    EXPECT_GT(plain.b, 0.2);  // the footprint straddles the edge
    const Rgb masked = filter_texture_masked(pyramid, st, dx, dy, options, [](TexCoord c) { return c.s < 0.5; });
    EXPECT_EQ(masked.b, 0);
    EXPECT_NEAR(masked.r, 1, 1e-6);
    // An all-true mask is plain EWA; an all-false mask is the bilinear sample at st.
    expect_near(filter_texture_masked(pyramid, st, dx, dy, options, [](TexCoord) { return true; }), plain, 1e-6, "all kept");
    expect_near(filter_texture_masked(pyramid, st, dx, dy, options, [](TexCoord) { return false; }), pyramid.bilinear(0, st), 0,
                "none kept");
}

TEST(TextureFilter, EwaOfAConstantTextureIsThatConstantForAnyFootprint) {
    const MipPyramid pyramid(ColorImage(16, 16, std::vector<Rgb>(256, Rgb{0.25f, 0.5f, 0.75f})), WrapMode::Repeat);
    for (const TexCoord dx : {TexCoord{0, 0}, TexCoord{100, 3}, TexCoord{1e-9, 0}, TexCoord{NAN, 0}})
        expect_near(filter_texture(pyramid, {0.5, 0.5}, dx, {0.01, 0.2}), {0.25f, 0.5f, 0.75f}, 1e-6, "");
}

TEST(TextureFilter, EveryFilterStaysWithinTheTexturesRangeForExtremeFootprints) {
    // Grazing views give derivatives of many tiles per pixel, thin ellipses and degenerate ones.
    const ColorImage image = random_image(64, 16, 12);
    float lo = 1, hi = 0;
    for (const Rgb& c : image.pixels()) lo = std::min({lo, c.r, c.g, c.b}), hi = std::max({hi, c.r, c.g, c.b});
    std::mt19937 rng(8);
    std::uniform_real_distribution<double> exponent(-8, 6), sign(-1, 1), coordinate(-1e4, 1e4);
    for (const WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
        const MipPyramid pyramid(image, wrap);
        for (int n = 0; n < 3000; ++n) {
            const auto d = [&] { return sign(rng) * std::pow(10.0, exponent(rng)); };
            const TexCoord st{coordinate(rng), coordinate(rng)}, dx{d(), d()}, dy{n % 3 == 0 ? TexCoord{0, 0} : TexCoord{d(), d()}};
            for (const TextureFilter filter : {TextureFilter::Trilinear, TextureFilter::EWA})
                for (const PixelWeight weight : {PixelWeight::QuadraticFormTable, PixelWeight::WeightMap2D}) {
                    const Rgb c = filter_texture(pyramid, st, dx, dy, {.filter = filter, .weight = weight});
                    for (const float v : {c.r, c.g, c.b})
                        ASSERT_TRUE(v >= lo - 1e-5f && v <= hi + 1e-5f) << v << " for dx " << dx.s << ", " << dx.t << " dy "
                                                                        << dy.s << ", " << dy.t << " (" << to_string(filter) << ")";
                }
        }
    }
}

TEST(TextureFilter, FilterNamesRoundTrip) {
    for (const TextureFilter f : {TextureFilter::Nearest, TextureFilter::Bilinear, TextureFilter::Trilinear, TextureFilter::EWA})
        EXPECT_EQ(parse_texture_filter(to_string(f)), f);
    for (const PixelWeight w : {PixelWeight::Exp, PixelWeight::Power8, PixelWeight::QuadraticFormTable, PixelWeight::WeightMap2D})
        EXPECT_EQ(parse_pixel_weight(to_string(w)), w);
    EXPECT_EQ(parse_texture_filter("EWA"), std::nullopt);
}

}  // namespace
}  // namespace reliefdf
