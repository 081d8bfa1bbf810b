#pragma once
// numpy arrays in and out of the bindings: arguments checked with ValueErrors that name them, and
// results that own their memory.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <memory>

namespace reliefdf::python {

/// `object` as a C-contiguous numpy array (numpy.ascontiguousarray: a copy only if it is not one
/// already), or a ValueError "<name> must be an array of numbers"; a MemoryError (no room for the
/// copy) stays a MemoryError, its message starting "<name>: ".
/// @param dtype the element type to convert to ("float64"), or none to keep the array's own.
nanobind::object contiguous(nanobind::handle object, const char* dtype, const char* name);

/// `object` as a numpy array as it is (numpy.asarray: an array is returned unchanged, however it is
/// laid out, a broadcast one included), with contiguous()'s errors.
nanobind::object array_of(nanobind::handle object, const char* name);

/// `object` as a C-contiguous float64 array of shape (N, columns); a ValueError naming `name` for any
/// other shape.
nanobind::ndarray<nanobind::numpy, const double, nanobind::ndim<2>, nanobind::c_contig> rows_of(nanobind::handle object,
                                                                                                std::size_t columns, const char* name);

/// A new 1D numpy array of n elements that owns its memory; `data` is where to write them (also
/// without the GIL, as long as the array is alive).
template <class T>
struct OwnedArray {
    explicit OwnedArray(std::size_t n) {
        std::unique_ptr<T[]> memory(new T[n]);
        data = memory.get();
        nanobind::capsule owner(memory.get(), [](void* p) noexcept { delete[] static_cast<T*>(p); });
        memory.release();
        array = nanobind::ndarray<nanobind::numpy, T, nanobind::ndim<1>>(data, {n}, owner);
    }
    T* data = nullptr;
    nanobind::ndarray<nanobind::numpy, T, nanobind::ndim<1>> array;
};

}  // namespace reliefdf::python
