#pragma once
// reliefdf.Volume, reliefdf.read and Volume.write: a baked volume as numpy views.
#include <nanobind/nanobind.h>

#include "reliefdf/runtime/volume.h"

namespace reliefdf::python {

void bind_volume(nanobind::module_& module);

/// A volume's metadata as a Python dict (int, float or str values).
nanobind::dict to_dict(const Parameters& parameters);

}  // namespace reliefdf::python
