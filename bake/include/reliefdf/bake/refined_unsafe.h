#pragma once
/// @file refined_unsafe.h
/// @brief The refined map as the paper stores it: r(P) itself, sampled at the voxel centres with no
/// safety margin (O. N. Romanyuk, O. O. Dudnyk, "Development of texturing methods for photorealistic
/// rendering", Vinnytsia National Technical University, 2017). r is not continuous and a trilinear
/// blend of its samples can exceed it, so a sphere tracer stepping this grid can step through the
/// relief: it is the unsafe variant `refined_unsafe`, kept to measure what the paper's storage gains
/// and what it costs (docs/algorithms.md, "The unsafe variants").
///
/// r(P) = inf over the admissible directions d (polar angle <= max_angle, the segment from the top
/// plane down to P clear of the solid) of the free length from P along d (refined_distance.h,
/// docs/algorithms.md "Definition"). It is computed by a direction search with exact ray walks
/// (surface_hit.h), per voxel:
///  1. the vertical, always admissible, gives an upper value; the Donnelly map's value at the voxel
///     (a lower bound of the distance, hence of r) ends the search once the two are within
///     `tolerance`;
///  2. the direction away from the Donnelly map's gradient (towards the nearest surface point);
///  3. a grid of directions about `coarse_step` apart over the cone, each walked only as far as the
///     best free length so far and tested for admissibility only when it beats it;
///  4. a pattern search around the best direction, halving its step down to `fine_step`.
/// Every value stored is the free length along an admissible direction, so it is never below r; the
/// search finds the least one up to its sampling (tests/test_refined.cpp holds it against a dense
/// brute force of CGAL ray casts).
#include <functional>
#include <vector>

#include "reliefdf/runtime/angles.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf {

struct RefinedUnsafeOptions {
    double max_angle = radians(80);    ///< theta max, radians in (0, pi/2)
    double tolerance = 0.05;           ///< texels: the search stops once its value is this close to the lower bound
    double coarse_step = radians(4);   ///< radians between the coarse directions
    double fine_step = radians(0.05);  ///< radians: the pattern search stops below this step
    /// Called with (rows done, total rows) from any thread; optional.
    std::function<void(int, int)> progress;
};

/// r at every voxel centre of `shape` (0 in the solid). `donnelly`: a Donnelly map of the same field
/// and shape that never exceeds the true distance (bake_donnelly or bake_donnelly_exact); it only
/// guides and ends the search. Multithreaded, the same values for any thread count. Throws
/// std::invalid_argument on a mismatched field or grid or an out-of-range option.
std::vector<float> bake_refined_unsafe(const HeightField& field, const VolumeShape& shape, const std::vector<float>& donnelly,
                                       const RefinedUnsafeOptions& options);

}  // namespace reliefdf
