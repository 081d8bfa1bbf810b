#include "numpy_arrays.h"

#include <string>

#include "errors.h"

namespace reliefdf::python {

namespace nb = nanobind;

namespace {

/// numpy.<function>(object[, dtype]): a MemoryError stays one ("<name>: " and numpy's words), what
/// is not an Exception (KeyboardInterrupt) goes on as it is, anything else is a ValueError.
nb::object converted(const char* function, nb::handle object, const char* dtype, const char* name) {
    const nb::object convert = nb::module_::import_("numpy").attr(function);
    try {
        return dtype ? convert(object, nb::arg("dtype") = dtype) : convert(object);
    } catch (nb::python_error& e) {
        if (e.matches(PyExc_MemoryError)) raise_memory_error(std::string(name) + ": " + nb::str(e.value()).c_str());
        if (!e.matches(PyExc_Exception)) throw;
        throw nb::value_error((std::string(name) + " must be an array of numbers").c_str());
    }
}

}  // namespace

nb::object array_of(nb::handle object, const char* name) { return converted("asarray", object, nullptr, name); }

nb::object contiguous(nb::handle object, const char* dtype, const char* name) {
    return converted("ascontiguousarray", object, dtype, name);
}

nb::ndarray<nb::numpy, const double, nb::ndim<2>, nb::c_contig> rows_of(nb::handle object, std::size_t columns, const char* name) {
    // The shape before the conversion to contiguous float64, which copies.
    const nb::object array = array_of(object, name);
    const nb::tuple shape = nb::cast<nb::tuple>(array.attr("shape"));
    if (shape.size() != 2 || nb::cast<std::size_t>(shape[1]) != columns)
        throw nb::value_error((std::string(name) + " must have shape (N, " + std::to_string(columns) + "), not " +
                               nb::str(shape).c_str())
                                  .c_str());
    return nb::cast<nb::ndarray<nb::numpy, const double, nb::ndim<2>, nb::c_contig>>(contiguous(array, "float64", name));
}

}  // namespace reliefdf::python
