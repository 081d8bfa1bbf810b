#pragma once
// reliefdf.Tracer: ReliefTracer over a Volume, numpy rays in, numpy results out, on all cores.
#include <nanobind/nanobind.h>

namespace reliefdf::python {

void bind_tracer(nanobind::module_& module);

}  // namespace reliefdf::python
