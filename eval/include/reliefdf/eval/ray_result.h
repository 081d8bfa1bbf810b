#pragma once
/// @file ray_result.h
/// @brief What one method does with one ray of a comparison, and the bins the steps are broken
/// down into.
#include <array>
#include <limits>

#include "reliefdf/runtime/relief_tracer.h"

namespace reliefdf::eval {

/// The error curves: |t - exact| after k = 1..kErrorCurveSteps fixed steps.
constexpr int kErrorCurveSteps = 32;

/// Where the steps go: the breakdown of the converge-mode steps of the file's variants, by the
/// height of each sample point above the surface right below it (texels; the upper edges of the
/// bins, the last open) and by the ray's polar angle (degrees, upper edges; the last bin ends at the
/// cone). docs/step_study.md reads them.
constexpr std::array<double, 6> kHeightBinEdges = {0.5, 1, 2, 4, 8, std::numeric_limits<double>::infinity()};
constexpr std::array<double, 5> kAngleBinEdges = {20, 40, 60, 70, 90};

/// What one method does with one ray.
struct RayResult {
    TraceHit hit;                                          ///< converge mode
    std::array<double, kErrorCurveSteps> error_after_k{};  ///< |t - exact| after k = 1..32 steps
    /// The file's variants: converge-mode steps by the height of their sample point (kHeightBinEdges;
    /// steps beyond the 32 of the trajectory are not counted).
    std::array<int, kHeightBinEdges.size()> steps_at_height{};
};

}  // namespace reliefdf::eval
