#pragma once
/// @file option_range.h
/// @brief The range of a numeric option: one place for the values that the CLI's flag and the Python
/// package's keyword of the same option accept.

namespace reliefdf {

/// [lo, hi], both included.
template <class T>
struct OptionRange {
    T lo;
    T hi;
};

/// Worker threads, 0 = all cores: `--threads` of bake and render, `threads` of the Python package.
inline constexpr OptionRange<int> kThreadsRange{0, 1024};

}  // namespace reliefdf
