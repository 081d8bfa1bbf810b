#include "errors.h"

#include "reliefdf/runtime/error.h"

namespace reliefdf::python {

void bind_errors(nanobind::module_& module) {
    // reliefdf::Error is every failure of a file (missing, unreadable, damaged, not a volume): an
    // OSError, as Python's own file errors are. Its message is the CLI's line after "error: ".
    static nanobind::exception<Error> error(module, "Error", PyExc_OSError);
    nanobind::setattr(error, "__doc__", nanobind::str("An unreadable, damaged or invalid file (an OSError); str(e) is the CLI's one-line message."));
}

void raise_memory_error(const std::string& message) {
    PyErr_SetString(PyExc_MemoryError, message.c_str());
    throw nanobind::python_error();
}

}  // namespace reliefdf::python
