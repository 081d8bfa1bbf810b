#pragma once
// reliefdf.bake (numpy heights -> Volume) and reliefdf.bake_file (height map file -> volume file).
#include <nanobind/nanobind.h>

namespace reliefdf::python {

void bind_bake(nanobind::module_& module);

}  // namespace reliefdf::python
