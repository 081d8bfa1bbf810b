#include "numpy_arrays.h"

#include <string>

namespace reliefdf::python {

namespace nb = nanobind;

nb::ndarray<nb::numpy, nb::c_contig, nb::device::cpu> contiguous(nb::handle object, const char* dtype) {
    const nb::module_ numpy = nb::module_::import_("numpy");
    const nb::object array = dtype ? numpy.attr("ascontiguousarray")(object, nb::arg("dtype") = dtype)
                                   : numpy.attr("ascontiguousarray")(object);
    return nb::cast<nb::ndarray<nb::numpy, nb::c_contig, nb::device::cpu>>(array);
}

nb::ndarray<nb::numpy, const double, nb::ndim<2>, nb::c_contig> rows_of(nb::handle object, std::size_t columns, const char* name) {
    nb::object array;
    try {
        array = nb::module_::import_("numpy").attr("ascontiguousarray")(object, nb::arg("dtype") = "float64");
    } catch (const nb::python_error&) {
        throw nb::value_error((std::string(name) + " must be an array of numbers").c_str());
    }
    const nb::tuple shape = nb::cast<nb::tuple>(array.attr("shape"));
    if (shape.size() != 2 || nb::cast<std::size_t>(shape[1]) != columns)
        throw nb::value_error((std::string(name) + " must have shape (N, " + std::to_string(columns) + "), not " +
                               nb::cast<std::string>(nb::str(shape)))
                                  .c_str());
    return nb::cast<nb::ndarray<nb::numpy, const double, nb::ndim<2>, nb::c_contig>>(array);
}

}  // namespace reliefdf::python
