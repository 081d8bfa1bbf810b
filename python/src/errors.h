#pragma once
// The package's error contract: an argument of the wrong type is a TypeError, a bad argument a
// ValueError, an unreadable or invalid file a reliefdf.Error (an OSError subclass), all with one-line
// messages (reliefdf.Error's the CLI's); memory that runs out is a MemoryError that says so.
#include <nanobind/nanobind.h>

#include <new>
#include <string>

namespace reliefdf::python {

/// Registers reliefdf.Error and the translation of reliefdf::Error into it.
void bind_errors(nanobind::module_& module);

/// Raises MemoryError with `message` (holding the GIL).
[[noreturn]] void raise_memory_error(const std::string& message);

/// body(), a std::bad_alloc in it raised as MemoryError "<what>: out of memory" (nanobind's own would
/// say only "std::bad_alloc"). Call it holding the GIL; body may release it.
template <class Body>
auto with_memory_error(const std::string& what, Body&& body) {
    try {
        return body();
    } catch (const std::bad_alloc&) {
        raise_memory_error(what + ": out of memory");
    }
}

}  // namespace reliefdf::python
