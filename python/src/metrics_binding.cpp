#include "metrics_binding.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <climits>
#include <cstdint>
#include <optional>
#include <string>

#include "arguments.h"
#include "numpy_arrays.h"
#include "reliefdf/eval/image_metrics.h"

namespace reliefdf::python {

namespace nb = nanobind;

namespace {

using eval::ImageMetricOptions;
using eval::RgbImage;

/// An image argument as float64 (height, width, channels), kept alive with the view of it.
struct ImageArgument {
    nb::object array;
    RgbImage image;
};

ImageArgument image_argument(nb::handle object, const char* name) {
    ImageArgument a{contiguous(object, "float64", name), {}};
    const nb::tuple shape = nb::cast<nb::tuple>(a.array.attr("shape"));
    if (shape.size() != 3 || nb::cast<std::size_t>(shape[2]) < 3)
        throw nb::value_error((std::string(name) + " must have shape (height, width, channels) with at least 3 channels "
                                                   "(R, G, B first), not " +
                               nb::str(shape).c_str())
                                  .c_str());
    const auto array = nb::cast<nb::ndarray<nb::numpy, const double, nb::ndim<3>, nb::c_contig>>(a.array);
    if (array.shape(0) > INT_MAX || array.shape(1) > INT_MAX || array.shape(2) > INT_MAX)
        throw nb::value_error((std::string(name) + " is too large").c_str());
    a.image = {int(array.shape(1)), int(array.shape(0)), int(array.shape(2)), {array.data(), array.size()}};
    return a;
}

/// The options of both metrics from their keywords; `mask_array` keeps the mask's array alive.
ImageMetricOptions metric_options(const RgbImage& image, nb::handle mask, const std::string& nonfinite, nb::object& mask_array) {
    ImageMetricOptions o;
    if (nonfinite == "clamp") o.non_finite = eval::NonFinite::Clamp;
    else if (nonfinite == "zero")
        o.non_finite = eval::NonFinite::Zero;
    else
        throw nb::value_error(("nonfinite: '" + nonfinite + "' is not clamp or zero").c_str());
    if (!mask.is_none()) {
        mask_array = contiguous(mask, "bool", "mask");
        const nb::tuple shape = nb::cast<nb::tuple>(mask_array.attr("shape"));
        if (shape.size() != 2 || nb::cast<std::size_t>(shape[0]) != std::size_t(image.height) ||
            nb::cast<std::size_t>(shape[1]) != std::size_t(image.width))
            throw nb::value_error(("mask must have shape (" + std::to_string(image.height) + ", " + std::to_string(image.width) +
                                   "), the image's height and width, not " + nb::str(shape).c_str())
                                      .c_str());
        const auto flags = nb::cast<nb::ndarray<nb::numpy, const bool, nb::ndim<2>, nb::c_contig>>(mask_array);
        o.mask = {reinterpret_cast<const std::uint8_t*>(flags.data()), flags.size()};  // numpy's bool: one byte, 0 or 1
    }
    return o;
}

double psnr(nb::handle image_object, nb::handle reference_object, nb::handle mask, const std::string& nonfinite) {
    const ImageArgument image = image_argument(image_object, "image"), reference = image_argument(reference_object, "reference");
    nb::object mask_array;
    const ImageMetricOptions options = metric_options(image.image, mask, nonfinite, mask_array);
    nb::gil_scoped_release release;
    return eval::psnr(image.image, reference.image, options);
}

double ssim(nb::handle image_object, nb::handle reference_object, nb::handle mask, const std::string& nonfinite,
            const std::string& luminance, const std::string& windows, const RealArgument& sigma, const IntArgument& radius,
            const RealArgument& k1, const RealArgument& k2) {
    const ImageArgument image = image_argument(image_object, "image"), reference = image_argument(reference_object, "reference");
    nb::object mask_array;
    ImageMetricOptions options = metric_options(image.image, mask, nonfinite, mask_array);
    if (luminance == "linear") options.luminance = eval::SsimLuminance::Linear;
    else if (luminance == "srgb")
        options.luminance = eval::SsimLuminance::Srgb;
    else
        throw nb::value_error(("luminance: '" + luminance + "' is not linear or srgb").c_str());
    if (windows == "inside") options.windows = eval::SsimWindows::Inside;
    else if (windows == "clipped")
        options.windows = eval::SsimWindows::Clipped;
    else
        throw nb::value_error(("windows: '" + windows + "' is not inside or clipped").c_str());
    // eval::ssim checks sigma, k1 and k2 itself (ValueError).
    options.sigma = real_of(sigma, "sigma");
    options.radius = integer_argument(radius, "radius", 0, eval::kMaxSsimRadius);
    options.k1 = real_of(k1, "k1");
    options.k2 = real_of(k2, "k2");
    nb::gil_scoped_release release;
    return eval::ssim(image.image, reference.image, options);
}

}  // namespace

void bind_image_metrics(nb::module_& m) {
    const ImageMetricOptions d;
    m.def("psnr", &psnr, nb::arg("image"), nb::arg("reference"), nb::kw_only(), nb::arg("mask") = nb::none(),
          nb::arg("nonfinite") = "clamp",
          "PSNR in dB (peak 1) of a linear RGB image against a reference: arrays of shape (height, width, channels), "
          "R, G, B first (further channels are ignored), converted to float64. Each channel is clamped to [0, 1]; the "
          "mean squared error is over every pixel and the three channels, or over the pixels where `mask` (height, width) "
          "is true. nonfinite: 'clamp' (NaN counts as 0, +inf and -inf clamp to 1 and 0) or 'zero' (every non-finite value "
          "counts as 0). inf where the images agree.\n"
          "Raises ValueError for shapes that do not match or an unknown option.");
    m.def("ssim", &ssim, nb::arg("image"), nb::arg("reference"), nb::kw_only(), nb::arg("mask") = nb::none(),
          nb::arg("nonfinite") = "clamp", nb::arg("luminance") = "linear", nb::arg("windows") = "inside",
          nb::arg("sigma") = d.sigma, nb::arg("radius") = d.radius, nb::arg("k1") = d.k1, nb::arg("k2") = d.k2,
          "Mean SSIM (Wang, Bovik, Sheikh and Simoncelli 2004, Gaussian window) of a linear RGB image against a "
          "reference, images as psnr takes them, on the Rec. 709 luminance of the clamped RGB (luminance='linear') or "
          "its sRGB encoding ('srgb'). The window: standard deviation sigma, truncated at radius pixels; constants "
          "K1, K2, dynamic range 1; population (not sample) moments. windows='inside': only the positions where the "
          "whole window lies inside the frame, as scikit-image's structural_similarity(gaussian_weights=True, "
          "sigma=1.5, use_sample_covariance=False, data_range=1); 'clipped': every pixel, the window clipped at the "
          "frame and its weights renormalised. With a mask, the windows use and the mean covers only the pixels where "
          "it is true. NaN where no position is left.\n"
          "Releases the GIL. Raises ValueError for shapes that do not match or a bad option.");
}

}  // namespace reliefdf::python
