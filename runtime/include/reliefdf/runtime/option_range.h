#pragma once
/// @file option_range.h
/// @brief The range of a numeric option: one place for the values that the CLI's flag and the Python
/// package's keyword of the same option accept.

#include <cstdint>

namespace reliefdf {

/// [lo, hi], both included.
template <class T>
struct OptionRange {
    T lo;
    T hi;
};

/// Worker threads, 0 = all cores: `--threads` of bake and render, `threads` of the Python package.
inline constexpr OptionRange<int> kThreadsRange{0, 1024};

/// A peak-memory limit in MiB: `--max-memory` of bake and render, `max_memory` of the Python package.
inline constexpr OptionRange<std::uint64_t> kMaxMemoryMibRange{1, std::uint64_t(1) << 40};

}  // namespace reliefdf
