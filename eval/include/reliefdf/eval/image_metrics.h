#pragma once
/// @file image_metrics.h
/// @brief PSNR and SSIM of a linear RGB image against a reference, the one implementation the
/// benches use (bench/bench_texture.cpp, and bench/render_metrics.py through the Python package).
///
/// SSIM is that of Z. Wang, A. C. Bovik, H. R. Sheikh and E. P. Simoncelli, "Image Quality
/// Assessment: From Error Visibility to Structural Similarity", IEEE TIP 13(4), 2004, with their
/// Gaussian window: at each window position, with the window's weighted means mx, my, variances
/// vx, vy and covariance cxy of the two luminances,
///     SSIM = (2 mx my + C1) (2 cxy + C2) / ((mx² + my² + C1) (vx + vy + C2)),
///     C1 = (K1 L)², C2 = (K2 L)², L = 1,
/// averaged over the window positions. The variances and covariance are the window's weighted
/// population moments (scikit-image's use_sample_covariance=False).
#include <cstddef>
#include <cstdint>
#include <span>

namespace reliefdf::eval {

/// A linear RGB image: width × height pixels, row-major from the top, `channels` interleaved values
/// per pixel, of which the first three are R, G, B (the rest, e.g. alpha, is ignored).
struct RgbImage {
    int width = 0, height = 0;
    int channels = 3;
    std::span<const double> values;  ///< width * height * channels
};

/// How a value that is not finite enters the metrics, which clamp every value to [0, 1].
enum class NonFinite {
    Zero,   ///< NaN, +inf and -inf count as 0 (black)
    Clamp,  ///< NaN counts as 0; +inf and -inf are clamped to 1 and 0 like any other value
};

/// The plane SSIM compares: the Rec. 709 luminance (0.2126 R + 0.7152 G + 0.0722 B) of the clamped
/// linear RGB, or that luminance sRGB-encoded (IEC 61966-2-1), as a display shows it.
enum class SsimLuminance { Linear,
                           Srgb };

/// Where SSIM's windows stand.
enum class SsimWindows {
    /// Only where the whole window lies inside the frame, every pixel of it weighted: scikit-image's
    /// structural_similarity(gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=1).
    Inside,
    /// At every pixel, the window clipped at the frame's edges and its weights renormalised over
    /// the pixels left.
    Clipped,
};

/// The largest SSIM window radius, pixels: far wider than any window the metric is meant with, and
/// small enough that the window's 2 radius + 1 weights are computed without overflow.
inline constexpr int kMaxSsimRadius = 65536;

struct ImageMetricOptions {
    /// Empty: every pixel is compared. Otherwise width * height flags (row-major), nonzero where a
    /// pixel is compared: PSNR sums the squared errors of those pixels, SSIM's window statistics use
    /// those pixels only (the window's weights renormalised over them), and SSIM is averaged over
    /// the window positions at those pixels.
    std::span<const std::uint8_t> mask;
    NonFinite non_finite = NonFinite::Clamp;
    // SSIM: the luminance compared, the window positions, the Gaussian window (standard deviation
    // `sigma` pixels, truncated at `radius` pixels: (2 radius + 1)² pixels) and the constants K1, K2.
    SsimLuminance luminance = SsimLuminance::Linear;
    SsimWindows windows = SsimWindows::Inside;
    double sigma = 1.5;
    int radius = 5;  ///< in [0, kMaxSsimRadius]
    double k1 = 0.01, k2 = 0.03;
};

/// The sum of the squared differences of the clamped channels over the compared pixels, and how
/// many values it sums (3 per pixel). The PSNR pooled over several images is that of the sum of
/// their SquaredErrors.
struct SquaredError {
    double sum = 0;
    std::size_t samples = 0;

    SquaredError& operator+=(const SquaredError& other) {
        sum += other.sum;
        samples += other.samples;
        return *this;
    }
    /// 10 log10(samples / sum) dB (peak 1): infinite where the images agree (also on no pixels).
    double psnr() const;
};

/// The squared errors of `image` against `reference` (same size; each channel clamped to [0, 1],
/// non-finite values as options.non_finite says). Throws std::invalid_argument for images of
/// different sizes, fewer than 3 channels, a `values` or `mask` of the wrong size.
SquaredError squared_error(const RgbImage& image, const RgbImage& reference, const ImageMetricOptions& options = {});

/// PSNR (dB) of `image` against `reference`: squared_error(...).psnr().
double psnr(const RgbImage& image, const RgbImage& reference, const ImageMetricOptions& options = {});

/// Mean SSIM of `image` against `reference` (see the file comment), on the luminance of the clamped
/// linear RGB; NaN where no window position is compared (a frame smaller than the window with
/// SsimWindows::Inside, or an empty mask). Throws std::invalid_argument as squared_error does, and
/// for a sigma that is not positive and finite, a radius outside [0, kMaxSsimRadius], or K1 or K2 not
/// finite.
double ssim(const RgbImage& image, const RgbImage& reference, const ImageMetricOptions& options = {});

}  // namespace reliefdf::eval
