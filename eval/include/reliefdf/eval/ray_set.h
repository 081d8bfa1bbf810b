#pragma once
/// @file ray_set.h
/// @brief The random rays every method of a comparison traces, each with its exact first hit.
#include <vector>

#include "reliefdf/eval/scene.h"
#include "reliefdf/runtime/direction_bins.h"

namespace reliefdf::eval {

/// A random ray of the comparison, and where it truly first meets the surface.
struct SampleRay {
    double x, y;  ///< entry, texel space
    Direction d;
    double exact;  ///< true first hit distance
};

/// Which rays: the same options give the same rays.
struct RaySetOptions {
    int rays = 100000;
    unsigned seed = 1;
    double max_angle_deg = 80;  ///< the cone of the directions, degrees from the downward normal
};

/// `options.rays` random rays from `options.seed` (entry uniform on the tile, direction uniform over
/// the cone), each with its exact first hit (the CGAL reference, reliefdf/reference/exact_ray.h).
std::vector<SampleRay> draw_rays(const Scene& scene, const RaySetOptions& options);

}  // namespace reliefdf::eval
