#pragma once
// reliefdf.psnr and reliefdf.ssim: the eval library's image metrics (reliefdf/eval/image_metrics.h)
// on numpy images, the one implementation the benches use.
#include <nanobind/nanobind.h>

namespace reliefdf::python {

void bind_image_metrics(nanobind::module_& module);

}  // namespace reliefdf::python
