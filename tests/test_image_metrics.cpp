// reliefdf/eval/image_metrics.h against references written from the definitions: the PSNR of a
// known mean squared error, and SSIM window by window from Wang et al. 2004 (each window's weighted
// means, then its centred second moments), with none of the implementation's shortcuts (no separable
// blur, no E[x²] - mean² form, no shared planes).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "reliefdf/eval/image_metrics.h"

namespace {

using reliefdf::eval::ImageMetricOptions;
using reliefdf::eval::NonFinite;
using reliefdf::eval::RgbImage;
using reliefdf::eval::SsimLuminance;
using reliefdf::eval::SsimWindows;

struct Pixels {
    int width, height, channels;
    std::vector<double> values;
    RgbImage view() const { return {width, height, channels, values}; }
    double* at(int i, int j) { return values.data() + (std::size_t(j) * width + i) * channels; }
};

/// A smooth pattern, an edge and noise (so every window has structure), values spilling a little
/// outside [0, 1] so that the clamp matters.
Pixels pattern(int width, int height, int channels, unsigned seed) {
    Pixels p{width, height, channels, std::vector<double>(std::size_t(width) * height * channels)};
    std::mt19937 random(seed);
    std::uniform_real_distribution<double> noise(-0.15, 0.15);
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i)
            for (int c = 0; c < channels; ++c)
                p.at(i, j)[c] = 0.5 + 0.4 * std::sin(0.3 * i + 0.2 * j + c) + (i > width / 2 ? 0.2 : -0.1) + noise(random);
    return p;
}

/// The other image: the first blurred a little, shifted and with other noise.
Pixels distorted(const Pixels& a, unsigned seed) {
    Pixels b = a;
    std::mt19937 random(seed);
    std::uniform_real_distribution<double> noise(-0.1, 0.1);
    for (int j = 0; j < a.height; ++j)
        for (int i = 0; i < a.width; ++i)
            for (int c = 0; c < a.channels; ++c) {
                const int i1 = std::min(i + 1, a.width - 1);
                b.at(i, j)[c] = 0.5 * (a.values[(std::size_t(j) * a.width + i) * a.channels + c] +
                                       a.values[(std::size_t(j) * a.width + i1) * a.channels + c]) +
                                0.05 + noise(random);
            }
    return b;
}

double clamp01(double x) { return std::isnan(x) ? 0.0 : std::min(1.0, std::max(0.0, x)); }

double luma(const Pixels& p, int i, int j, SsimLuminance luminance) {
    const double* c = p.values.data() + (std::size_t(j) * p.width + i) * p.channels;
    const double y = 0.2126 * clamp01(c[0]) + 0.7152 * clamp01(c[1]) + 0.0722 * clamp01(c[2]);
    if (luminance == SsimLuminance::Linear) return y;
    return y <= 0.0031308 ? 12.92 * y : 1.055 * std::pow(y, 1 / 2.4) - 0.055;
}

/// Mean SSIM by the paper's formula, one window at a time. `mask` empty: every pixel.
double brute_force_ssim(const Pixels& a, const Pixels& b, const std::vector<std::uint8_t>& mask, const ImageMetricOptions& o) {
    const int r = o.radius;
    const auto in_mask = [&](int i, int j) { return mask.empty() || mask[std::size_t(j) * a.width + i] != 0; };
    double sum = 0;
    int positions = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            const bool whole = x >= r && y >= r && x + r < a.width && y + r < a.height;
            if ((o.windows == SsimWindows::Inside && !whole) || !in_mask(x, y)) continue;
            // The window's pixels in the frame and the mask, and their Gaussian weights, normalised.
            std::vector<double> w, xs, ys;
            double total = 0;
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                    const int i = x + dx, j = y + dy;
                    if (i < 0 || j < 0 || i >= a.width || j >= a.height || !in_mask(i, j)) continue;
                    w.push_back(std::exp(-(dx * dx + dy * dy) / (2 * o.sigma * o.sigma)));
                    xs.push_back(luma(a, i, j, o.luminance));
                    ys.push_back(luma(b, i, j, o.luminance));
                    total += w.back();
                }
            double mx = 0, my = 0;
            for (std::size_t k = 0; k < w.size(); ++k) mx += w[k] / total * xs[k], my += w[k] / total * ys[k];
            double vx = 0, vy = 0, cxy = 0;
            for (std::size_t k = 0; k < w.size(); ++k) {
                vx += w[k] / total * (xs[k] - mx) * (xs[k] - mx);
                vy += w[k] / total * (ys[k] - my) * (ys[k] - my);
                cxy += w[k] / total * (xs[k] - mx) * (ys[k] - my);
            }
            const double c1 = o.k1 * o.k1, c2 = o.k2 * o.k2;
            sum += (2 * mx * my + c1) * (2 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2));
            ++positions;
        }
    return sum / positions;
}

TEST(ImageMetrics, SsimWithWholeWindowsMatchesAWindowByWindowComputationOfWangEtAl) {
    const Pixels a = pattern(29, 23, 3, 1), b = distorted(a, 2);
    const ImageMetricOptions options;  // linear luminance, windows inside the frame: scikit-image's
    const double expected = brute_force_ssim(a, b, {}, options);
    EXPECT_GT(expected, 0.2);
    EXPECT_LT(expected, 0.95);  // far from 1: the comparison says something
    EXPECT_NEAR(reliefdf::eval::ssim(a.view(), b.view(), options), expected, 1e-12);
}

TEST(ImageMetrics, SsimWithClippedWindowsAMaskAndSrgbLuminanceMatchesAWindowByWindowComputation) {
    const Pixels a = pattern(31, 19, 4, 3), b = distorted(a, 4);  // a fourth channel, ignored
    std::vector<std::uint8_t> mask(std::size_t(a.width) * a.height);
    for (int j = 0; j < a.height; ++j)
        for (int i = 0; i < a.width; ++i) mask[std::size_t(j) * a.width + i] = j > 4 + i / 3;  // a horizon, as a view's sky
    ImageMetricOptions options;
    options.mask = mask;
    options.luminance = SsimLuminance::Srgb;
    options.windows = SsimWindows::Clipped;
    options.sigma = 1.2;
    options.radius = 4;
    const double expected = brute_force_ssim(a, b, mask, options);
    EXPECT_NEAR(reliefdf::eval::ssim(a.view(), b.view(), options), expected, 1e-12);
    // Each option changes the result: the brute force tells them apart, so the comparison above
    // tests each.
    ImageMetricOptions linear = options;
    linear.luminance = SsimLuminance::Linear;
    EXPECT_GT(std::abs(expected - brute_force_ssim(a, b, mask, linear)), 1e-3);
    EXPECT_NEAR(reliefdf::eval::ssim(a.view(), b.view(), linear), brute_force_ssim(a, b, mask, linear), 1e-12);
    ImageMetricOptions unmasked = options;
    unmasked.mask = {};
    EXPECT_GT(std::abs(expected - brute_force_ssim(a, b, {}, unmasked)), 1e-3);
    EXPECT_NEAR(reliefdf::eval::ssim(a.view(), b.view(), unmasked), brute_force_ssim(a, b, {}, unmasked), 1e-12);
}

TEST(ImageMetrics, SsimOfAnImageWithItselfIsOneAndNaNWhereNoWindowFits) {
    const Pixels a = pattern(16, 16, 3, 5);
    EXPECT_NEAR(reliefdf::eval::ssim(a.view(), a.view()), 1.0, 1e-12);
    const Pixels small = pattern(10, 30, 3, 6);  // narrower than the 11-pixel window
    EXPECT_TRUE(std::isnan(reliefdf::eval::ssim(small.view(), small.view())));
    ImageMetricOptions clipped;
    clipped.windows = SsimWindows::Clipped;
    EXPECT_NEAR(reliefdf::eval::ssim(small.view(), small.view(), clipped), 1.0, 1e-12);
}

TEST(ImageMetrics, PsnrIsTenLog10OfOneOverTheMeanSquaredErrorOfTheClampedChannels) {
    Pixels a{4, 2, 3, std::vector<double>(24, 0.5)}, b = a;
    for (double& v : b.values) v = 0.6;  // every error 0.1: MSE 0.01, 20 dB
    EXPECT_NEAR(reliefdf::eval::psnr(a.view(), b.view()), 20.0, 1e-12);
    b.at(1, 1)[2] = 7.0;  // clamped to 1: an error of 0.5 in one of 24 values
    const double mse = (23 * 0.01 + 0.25) / 24;
    EXPECT_NEAR(reliefdf::eval::psnr(a.view(), b.view()), 10 * std::log10(1 / mse), 1e-12);
    const reliefdf::eval::SquaredError e = reliefdf::eval::squared_error(a.view(), b.view());
    EXPECT_EQ(e.samples, 24u);
    EXPECT_NEAR(e.sum, 23 * 0.01 + 0.25, 1e-15);
    EXPECT_EQ(reliefdf::eval::psnr(a.view(), a.view()), std::numeric_limits<double>::infinity());
}

TEST(ImageMetrics, PsnrPooledOverImagesIsThatOfTheirSummedSquaredErrors) {
    const Pixels a = pattern(8, 6, 3, 7), b = distorted(a, 8), c = pattern(8, 6, 3, 9), d = distorted(c, 10);
    // The two pairs stacked into one image of twice the height.
    Pixels ac = a, bd = b;
    ac.height = bd.height = 12;
    ac.values.insert(ac.values.end(), c.values.begin(), c.values.end());
    bd.values.insert(bd.values.end(), d.values.begin(), d.values.end());
    reliefdf::eval::SquaredError pooled = reliefdf::eval::squared_error(a.view(), b.view());
    pooled += reliefdf::eval::squared_error(c.view(), d.view());
    EXPECT_NEAR(pooled.psnr(), reliefdf::eval::psnr(ac.view(), bd.view()), 1e-12);
    EXPECT_GT(std::abs(pooled.psnr() - reliefdf::eval::psnr(a.view(), b.view())), 0.01);
}

TEST(ImageMetrics, NonFiniteValuesCountAsZeroOrClampAsTheOptionSays) {
    Pixels a{2, 1, 3, {0.25, 0.25, 0.25, 0.25, 0.25, 0.25}}, b = a;
    const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
    b.values = {inf, 0.25, 0.25, nan, 0.25, -inf};
    ImageMetricOptions zero, clamp;
    zero.non_finite = NonFinite::Zero;
    clamp.non_finite = NonFinite::Clamp;
    // Zero: +inf, NaN and -inf are 0, errors 0.25 each. Clamp: +inf is 1 (0.75), NaN and -inf 0.
    EXPECT_NEAR(reliefdf::eval::squared_error(a.view(), b.view(), zero).sum, 3 * 0.0625, 1e-15);
    EXPECT_NEAR(reliefdf::eval::squared_error(a.view(), b.view(), clamp).sum, 0.5625 + 2 * 0.0625, 1e-15);
}

TEST(ImageMetrics, TheMaskLeavesOutThePixelsItClears) {
    Pixels a{3, 1, 3, std::vector<double>(9, 0.5)}, b = a;
    b.at(2, 0)[0] = 0.0;
    const std::vector<std::uint8_t> mask{1, 1, 0};
    ImageMetricOptions masked;
    masked.mask = mask;
    EXPECT_EQ(reliefdf::eval::squared_error(a.view(), b.view(), masked).samples, 6u);
    EXPECT_EQ(reliefdf::eval::psnr(a.view(), b.view(), masked), std::numeric_limits<double>::infinity());
    EXPECT_LT(reliefdf::eval::psnr(a.view(), b.view()), 20);
}

TEST(ImageMetrics, RejectsImagesOfDifferentSizesTooFewChannelsAndAMaskOfTheWrongSize) {
    const Pixels a = pattern(12, 12, 3, 11), b = pattern(12, 11, 3, 12), grey = pattern(12, 12, 3, 13);
    EXPECT_THROW(reliefdf::eval::psnr(a.view(), b.view()), std::invalid_argument);
    EXPECT_THROW(reliefdf::eval::ssim(a.view(), b.view()), std::invalid_argument);
    RgbImage two_channels = grey.view();
    two_channels.channels = 2;
    two_channels.values = two_channels.values.first(12 * 12 * 2);
    EXPECT_THROW(reliefdf::eval::psnr(two_channels, two_channels), std::invalid_argument);
    RgbImage short_values = a.view();
    short_values.values = short_values.values.first(10);
    EXPECT_THROW(reliefdf::eval::psnr(short_values, a.view()), std::invalid_argument);
    const std::vector<std::uint8_t> mask(10, 1);
    ImageMetricOptions bad_mask;
    bad_mask.mask = mask;
    EXPECT_THROW(reliefdf::eval::ssim(a.view(), grey.view(), bad_mask), std::invalid_argument);
    ImageMetricOptions bad_sigma;
    bad_sigma.sigma = 0;
    EXPECT_THROW(reliefdf::eval::ssim(a.view(), grey.view(), bad_sigma), std::invalid_argument);
}

TEST(ImageMetrics, TakesWindowRadiiUpToTheLargestAndRefusesOthers) {
    const Pixels a = pattern(12, 12, 3, 21), b = pattern(12, 12, 3, 22);
    ImageMetricOptions options;
    options.windows = SsimWindows::Clipped;
    options.radius = 11;  // the window clipped at the frame: no pixel lies farther away
    const double clipped = reliefdf::eval::ssim(a.view(), b.view(), options);
    options.radius = reliefdf::eval::kMaxSsimRadius;
    EXPECT_EQ(reliefdf::eval::ssim(a.view(), b.view(), options), clipped);
    for (const int radius : {-1, reliefdf::eval::kMaxSsimRadius + 1}) {
        options.radius = radius;
        EXPECT_THROW(reliefdf::eval::ssim(a.view(), b.view(), options), std::invalid_argument) << radius;
    }
}

}  // namespace
