#pragma once
// The package's error contract: an argument of the wrong type is a TypeError, a bad argument a
// ValueError, an unreadable or invalid file a reliefdf.Error (an OSError subclass), all with one-line
// messages (reliefdf.Error's the CLI's).
#include <nanobind/nanobind.h>

namespace reliefdf::python {

/// Registers reliefdf.Error and the translation of reliefdf::Error into it.
void bind_errors(nanobind::module_& module);

}  // namespace reliefdf::python
