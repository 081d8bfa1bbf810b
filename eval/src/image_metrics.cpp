#include "reliefdf/eval/image_metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace reliefdf::eval {
namespace {

/// Throws std::invalid_argument unless `image` is a well-formed RgbImage (`name` says which).
void check_image(const RgbImage& image, const char* name) {
    if (image.width < 0 || image.height < 0) throw std::invalid_argument(std::string(name) + ": negative size");
    if (image.channels < 3) throw std::invalid_argument(std::string(name) + ": fewer than 3 channels");
    if (image.values.size() != std::size_t(image.width) * std::size_t(image.height) * std::size_t(image.channels))
        throw std::invalid_argument(std::string(name) + ": " + std::to_string(image.values.size()) + " values for " +
                                    std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                                    std::to_string(image.channels));
}

void check_pair(const RgbImage& image, const RgbImage& reference, const ImageMetricOptions& options) {
    check_image(image, "image");
    check_image(reference, "reference");
    if (image.width != reference.width || image.height != reference.height)
        throw std::invalid_argument("the image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                    ", the reference " + std::to_string(reference.width) + "x" + std::to_string(reference.height));
    if (!options.mask.empty() && options.mask.size() != std::size_t(image.width) * std::size_t(image.height))
        throw std::invalid_argument("mask: " + std::to_string(options.mask.size()) + " flags for " + std::to_string(image.width) +
                                    "x" + std::to_string(image.height) + " pixels");
}

/// A channel value clamped to [0, 1], the non-finite ones as `non_finite` says.
double clamped(double x, NonFinite non_finite) {
    if (std::isnan(x)) return 0;
    if (std::isinf(x) && non_finite == NonFinite::Zero) return 0;
    return std::clamp(x, 0.0, 1.0);
}

bool compared(const ImageMetricOptions& options, std::size_t pixel) { return options.mask.empty() || options.mask[pixel] != 0; }

/// The luminance SSIM compares, of pixel `pixel`.
double luminance(const RgbImage& image, std::size_t pixel, const ImageMetricOptions& options) {
    const double* c = image.values.data() + pixel * std::size_t(image.channels);
    const double y = 0.2126 * clamped(c[0], options.non_finite) + 0.7152 * clamped(c[1], options.non_finite) +
                     0.0722 * clamped(c[2], options.non_finite);
    if (options.luminance == SsimLuminance::Linear) return y;
    return y <= 0.0031308 ? 12.92 * y : 1.055 * std::pow(y, 1 / 2.4) - 0.055;
}

}  // namespace

double SquaredError::psnr() const {
    return sum == 0 ? std::numeric_limits<double>::infinity() : 10 * std::log10(double(samples) / sum);
}

SquaredError squared_error(const RgbImage& image, const RgbImage& reference, const ImageMetricOptions& options) {
    check_pair(image, reference, options);
    const std::size_t n = std::size_t(image.width) * std::size_t(image.height);
    SquaredError e;
    for (std::size_t i = 0; i < n; ++i) {
        if (!compared(options, i)) continue;
        const double* p = image.values.data() + i * std::size_t(image.channels);
        const double* q = reference.values.data() + i * std::size_t(reference.channels);
        const double dr = clamped(p[0], options.non_finite) - clamped(q[0], options.non_finite);
        const double dg = clamped(p[1], options.non_finite) - clamped(q[1], options.non_finite);
        const double db = clamped(p[2], options.non_finite) - clamped(q[2], options.non_finite);
        e.sum += dr * dr + dg * dg + db * db;
        e.samples += 3;
    }
    return e;
}

double psnr(const RgbImage& image, const RgbImage& reference, const ImageMetricOptions& options) {
    return squared_error(image, reference, options).psnr();
}

double ssim(const RgbImage& image, const RgbImage& reference, const ImageMetricOptions& options) {
    check_pair(image, reference, options);
    if (!(options.sigma > 0) || !std::isfinite(options.sigma)) throw std::invalid_argument("sigma must be positive and finite");
    if (options.radius < 0 || options.radius > kMaxSsimRadius)
        throw std::invalid_argument("radius must lie in [0, " + std::to_string(kMaxSsimRadius) + "]");
    if (!std::isfinite(options.k1) || !std::isfinite(options.k2)) throw std::invalid_argument("K1 and K2 must be finite");
    const int width = image.width, height = image.height, radius = options.radius;
    const std::size_t n = std::size_t(width) * std::size_t(height);
    std::vector<double> g(std::size_t(2 * radius + 1));
    for (int k = -radius; k <= radius; ++k) g[std::size_t(k + radius)] = std::exp(-double(k) * k / (2 * options.sigma * options.sigma));

    // The window's weighted sums, as planes blurred separably (zero outside the frame and the mask):
    // the weight itself, x, y, x², y², xy. Dividing by the first normalises the window over the
    // pixels it holds, so that the unnormalised kernel serves.
    std::array<std::vector<double>, 6> planes;
    for (auto& p : planes) p.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        if (!compared(options, i)) continue;
        const double x = luminance(image, i, options), y = luminance(reference, i, options);
        planes[0][i] = 1, planes[1][i] = x, planes[2][i] = y;
        planes[3][i] = x * x, planes[4][i] = y * y, planes[5][i] = x * y;
    }
    // One pass of the window along the rows (step 1) or the columns (step width) from `src` into `dst`.
    auto blur_pass = [&](const std::vector<double>& src, std::vector<double>& dst, bool along_columns) {
        const std::ptrdiff_t step = along_columns ? width : 1;
        const int extent = along_columns ? height : width;
        for (int j = 0; j < height; ++j)
            for (int i = 0; i < width; ++i) {
                const int at = along_columns ? j : i;
                const std::ptrdiff_t centre = std::ptrdiff_t(j) * width + i;
                double s = 0;
                for (int k = std::max(-radius, -at); k <= std::min(radius, extent - 1 - at); ++k)
                    s += g[std::size_t(k + radius)] * src[std::size_t(centre + k * step)];
                dst[std::size_t(centre)] = s;
            }
    };
    std::vector<double> tmp(n);
    for (auto& p : planes) blur_pass(p, tmp, false), blur_pass(tmp, p, true);

    const double c1 = options.k1 * options.k1, c2 = options.k2 * options.k2;  // (K L)², L = 1
    const bool inside_only = options.windows == SsimWindows::Inside;
    double sum = 0;
    std::size_t positions = 0;
    for (int j = 0; j < height; ++j) {
        if (inside_only && (j < radius || j >= height - radius)) continue;
        for (int i = 0; i < width; ++i) {
            if (inside_only && (i < radius || i >= width - radius)) continue;
            const std::size_t p = std::size_t(j) * std::size_t(width) + std::size_t(i);
            if (!compared(options, p)) continue;
            const double w = planes[0][p];
            const double mx = planes[1][p] / w, my = planes[2][p] / w;
            const double vx = std::max(0.0, planes[3][p] / w - mx * mx), vy = std::max(0.0, planes[4][p] / w - my * my);
            const double cxy = planes[5][p] / w - mx * my;
            sum += (2 * mx * my + c1) * (2 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2));
            ++positions;
        }
    }
    return positions == 0 ? std::numeric_limits<double>::quiet_NaN() : sum / double(positions);
}

}  // namespace reliefdf::eval
