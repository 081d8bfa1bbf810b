#pragma once
// Number arguments as Python passes them, converted by the bindings themselves with each keyword's
// name and range, as the CLI checks its flags. nanobind's own casters take True for 1 and answer an
// int beyond the C type's range (2**63) with a multi-line TypeError listing the signature; these take
// any object, so the function runs and says in one line what is wrong with which argument.
#include <nanobind/nanobind.h>

#include <concepts>
#include <string>
#include <string_view>
#include <utility>

#include "reliefdf/runtime/option_range.h"

namespace reliefdf::python {

/// An argument as given. Signatures and the stubs show them as int, float and tuple[int, int].
struct IntArgument {
    nanobind::object value;
};
struct RealArgument {
    nanobind::object value;
};
/// resize=(width, height).
struct SizeArgument {
    nanobind::object value;
};

/// type(value).__name__: "bool", "ndarray", "NoneType".
std::string type_name_of(nanobind::handle value);

/// Raises TypeError "<name> must be <expected>, not <type name>".
[[noreturn]] void raise_wrong_type(std::string_view name, std::string_view expected, nanobind::handle value);

/// Raises ValueError "<name>: <value> is not a whole number in [lo, hi]" (or "a finite number"), each
/// number as Python writes it.
[[noreturn]] void raise_out_of_range(std::string_view name, nanobind::handle value, bool integral, nanobind::handle lo,
                                     nanobind::handle hi);

/// The argument as a Python int (Python's or numpy's, anything with __index__), or a TypeError for a
/// bool (Python's or numpy's: never a count) and anything else.
nanobind::object integer_of(const IntArgument& argument, std::string_view name);

/// `argument` as a T in [lo, hi]: integer_of's TypeErrors, a ValueError (raise_out_of_range) for
/// an int of any size outside the range.
template <std::integral T>
T integer_argument(const IntArgument& argument, std::string_view name, T lo, T hi) {
    const nanobind::object value = integer_of(argument, name);
    const nanobind::int_ low(lo), high(hi);
    if (value < low || value > high) raise_out_of_range(name, value, true, low, high);
    return nanobind::cast<T>(value);
}

/// integer_argument over one of the library's option ranges (the CLI's flag takes the same).
template <std::integral T>
T integer_argument(const IntArgument& argument, std::string_view name, OptionRange<T> range) {
    return integer_argument(argument, name, range.lo, range.hi);
}

/// `argument` as a double in [lo, hi]: a TypeError for a bool (Python's or numpy's) or a non-number,
/// a ValueError (raise_out_of_range) for NaN, a value outside the range or an int too large for a
/// double.
double real_argument(const RealArgument& argument, std::string_view name, double lo, double hi);
inline double real_argument(const RealArgument& argument, std::string_view name, OptionRange<double> range) {
    return real_argument(argument, name, range.lo, range.hi);
}

/// `argument` as a double, NaN and infinities included (for what the library checks itself): the
/// TypeErrors of real_argument, a ValueError for an int too large for a double.
double real_of(const RealArgument& argument, std::string_view name);

/// resize=(width, height): a tuple or list of two integers each in `side` (named "resize width" and
/// "resize height"), or a TypeError "resize must be (width, height), two integers, not <type>".
std::pair<int, int> size_argument(const SizeArgument& argument, std::string_view name, OptionRange<int> side);

}  // namespace reliefdf::python

namespace nanobind::detail {

// Each takes every object (the binding converts it, above), and gives back from C++ the object held.
#define RELIEFDF_ANY_OBJECT_CASTER(Type, type_name)                                       \
    template <>                                                                           \
    struct type_caster<Type> {                                                            \
        NB_TYPE_CASTER(Type, const_name(type_name))                                       \
        bool from_python(handle src, uint32_t, cleanup_list*) noexcept {                  \
            value.value = borrow(src);                                                    \
            return true;                                                                  \
        }                                                                                 \
        static handle from_cpp(const Type& argument, rv_policy, cleanup_list*) noexcept { \
            return argument.value.inc_ref();                                              \
        }                                                                                 \
    };
RELIEFDF_ANY_OBJECT_CASTER(reliefdf::python::IntArgument, "int")
RELIEFDF_ANY_OBJECT_CASTER(reliefdf::python::RealArgument, "float")
RELIEFDF_ANY_OBJECT_CASTER(reliefdf::python::SizeArgument, "tuple[int, int]")
#undef RELIEFDF_ANY_OBJECT_CASTER

}  // namespace nanobind::detail
