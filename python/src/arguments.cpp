#include "arguments.h"

#include <nanobind/stl/string.h>

#include <optional>

namespace reliefdf::python {

namespace nb = nanobind;

namespace {

/// Python's bool, or numpy's (whose __index__ numpy still honours, with a warning).
bool is_bool(nb::handle value) {
    if (PyBool_Check(value.ptr())) return true;
    const nb::object numpy = nb::module_::import_("numpy");
    return nb::isinstance(value, numpy.attr("bool_"));
}

}  // namespace

std::string type_name_of(nb::handle value) { return nb::cast<std::string>(value.type().attr("__name__")); }

void raise_wrong_type(std::string_view name, std::string_view expected, nb::handle value) {
    throw nb::type_error((std::string(name) + " must be " + std::string(expected) + ", not " + type_name_of(value)).c_str());
}

void raise_out_of_range(std::string_view name, nb::handle value, bool integral, nb::handle lo, nb::handle hi) {
    const auto text = [](nb::handle v) { return std::string(nb::repr(v).c_str()); };
    throw nb::value_error((std::string(name) + ": " + text(value) + " is not " + (integral ? "a whole number" : "a finite number") +
                           " in [" + text(lo) + ", " + text(hi) + "]")
                              .c_str());
}

nb::object integer_of(const IntArgument& argument, std::string_view name) {
    if (is_bool(argument.value)) raise_wrong_type(name, "an integer", argument.value);
    PyObject* index = PyNumber_Index(argument.value.ptr());
    if (!index) {
        if (!PyErr_ExceptionMatches(PyExc_TypeError)) throw nb::python_error();
        PyErr_Clear();
        raise_wrong_type(name, "an integer", argument.value);
    }
    return nb::steal(index);
}

namespace {

/// The argument as a double, nullopt for an int beyond a double's range; TypeError for a bool and a
/// non-number.
std::optional<double> double_of(const RealArgument& argument, std::string_view name) {
    if (is_bool(argument.value)) raise_wrong_type(name, "a number", argument.value);
    const double value = PyFloat_AsDouble(argument.value.ptr());
    if (value == -1.0 && PyErr_Occurred()) {
        if (PyErr_ExceptionMatches(PyExc_OverflowError)) {
            PyErr_Clear();
            return std::nullopt;
        }
        if (!PyErr_ExceptionMatches(PyExc_TypeError)) throw nb::python_error();
        PyErr_Clear();
        raise_wrong_type(name, "a number", argument.value);
    }
    return value;
}

}  // namespace

double real_of(const RealArgument& argument, std::string_view name) {
    const std::optional<double> value = double_of(argument, name);
    if (!value) throw nb::value_error((std::string(name) + ": " + nb::repr(argument.value).c_str() + " is not a finite number").c_str());
    return *value;
}

double real_argument(const RealArgument& argument, std::string_view name, double lo, double hi) {
    const std::optional<double> value = double_of(argument, name);
    if (!value) raise_out_of_range(name, argument.value, false, nb::float_(lo), nb::float_(hi));
    if (!(*value >= lo && *value <= hi)) raise_out_of_range(name, nb::float_(*value), false, nb::float_(lo), nb::float_(hi));
    return *value;
}

std::pair<int, int> size_argument(const SizeArgument& argument, std::string_view name, OptionRange<int> side_range) {
    const nb::handle value = argument.value;
    if (!(nb::isinstance<nb::tuple>(value) || nb::isinstance<nb::list>(value)) || nb::len(value) != 2)
        raise_wrong_type(name, "(width, height), two integers", value);
    const auto side = [&](Py_ssize_t i, const char* which) {
        const nb::object item = nb::steal(PySequence_GetItem(value.ptr(), i));
        if (!item.is_valid()) throw nb::python_error();
        return integer_argument(IntArgument{item}, std::string(name) + " " + which, side_range);
    };
    return {side(0, "width"), side(1, "height")};
}

}  // namespace reliefdf::python
