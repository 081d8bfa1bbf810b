#pragma once
// The package's error contract: a bad argument is a ValueError, an unreadable or invalid file a
// reliefdf.Error (an OSError subclass); both carry the one-line message the CLI prints.
#include <nanobind/nanobind.h>

#include <concepts>
#include <string>
#include <string_view>

namespace reliefdf::python {

/// Registers reliefdf.Error and the translation of reliefdf::Error into it.
void bind_errors(nanobind::module_& module);

/// Refuses (ValueError) an argument outside [lo, hi]; NaN is outside every range.
/// @param name the keyword, as the message names it ("slices: 0 is not a whole number in [1, 4096]").
template <class T>
void check_range(std::string_view name, T value, T lo, T hi) {
    if (!(value >= lo && value <= hi)) {
        const char* kind = std::integral<T> ? "a whole number" : "a finite number";
        auto text = [](T v) { return std::string(nanobind::repr(nanobind::cast(v)).c_str()); };
        throw nanobind::value_error((std::string(name) + ": " + text(value) + " is not " + kind + " in [" + text(lo) + ", " +
                                     text(hi) + "]").c_str());
    }
}

}  // namespace reliefdf::python
