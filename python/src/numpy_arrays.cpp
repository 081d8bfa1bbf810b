#include "numpy_arrays.h"

#include <string>

namespace reliefdf::python {

namespace nb = nanobind;

nb::object contiguous(nb::handle object, const char* dtype, const char* name) {
    const nb::object convert = nb::module_::import_("numpy").attr("ascontiguousarray");
    try {
        return dtype ? convert(object, nb::arg("dtype") = dtype) : convert(object);
    } catch (const nb::python_error&) {
        throw nb::value_error((std::string(name) + " must be an array of numbers").c_str());
    }
}

nb::ndarray<nb::numpy, const double, nb::ndim<2>, nb::c_contig> rows_of(nb::handle object, std::size_t columns, const char* name) {
    const nb::object array = contiguous(object, "float64", name);
    const nb::tuple shape = nb::cast<nb::tuple>(array.attr("shape"));
    if (shape.size() != 2 || nb::cast<std::size_t>(shape[1]) != columns)
        throw nb::value_error((std::string(name) + " must have shape (N, " + std::to_string(columns) + "), not " +
                               nb::str(shape).c_str())
                                  .c_str());
    return nb::cast<nb::ndarray<nb::numpy, const double, nb::ndim<2>, nb::c_contig>>(array);
}

}  // namespace reliefdf::python
