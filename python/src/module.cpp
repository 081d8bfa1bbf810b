// reliefdf._reliefdf: the extension module behind the `reliefdf` Python package (python/reliefdf).
#include <nanobind/nanobind.h>

#include "bake_binding.h"
#include "errors.h"
#include "metrics_binding.h"
#include "tracer_binding.h"
#include "volume_binding.h"

NB_MODULE(_reliefdf, m) {
    m.doc() = "reliefdf: distance volumes for per-pixel displacement mapping (bindings of the C++ libraries)";
    m.attr("__version__") = RELIEFDF_VERSION;
    reliefdf::python::bind_errors(m);
    reliefdf::python::bind_volume(m);
    reliefdf::python::bind_bake(m);
    reliefdf::python::bind_tracer(m);
    reliefdf::python::bind_image_metrics(m);
}
