#pragma once
/// @file surface_hit.h
/// @brief The exact first intersection of a ray with the triangulated height field, by walking the
/// lattice cells it crosses (J. Amanatides & A. Woo, "A Fast Voxel Traversal Algorithm for Ray
/// Tracing", Eurographics 1987) and intersecting their two triangles in closed form. It is the
/// runtime's final approach after sphere tracing (no CGAL; the tests hold it against the CGAL
/// ray caster), cheap when it starts close to the surface.
#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/height_pyramid.h"
#include "reliefdf/runtime/ray.h"

namespace reliefdf {

/// Distance along the unit direction d from the origin (lattice space u, v; depth z) to the first
/// point of the solid (the surface, or the floor at depth_texels): 0 when the origin is in it; +inf
/// when the ray leaves the relief through the top plane (z < 0) or travels more than t_max without
/// a hit. `cells` (optional) receives the fetches of the walk: each cell visited reads its 4 samples
/// (one gather on a GPU), each block tested one texel of the pyramid.
/// @param pyramid optional, of the same field: the walk then skips every block of cells the ray
/// crosses above the block's highest sample (Tevs et al. 2008), with the same result; without it, it
/// visits every cell.
double first_surface_hit_lattice(const HeightField& field, double depth_texels, double u, double v, double z,
                                 const Direction& d, double t_max, int* cells = nullptr,
                                 const HeightPyramid* pyramid = nullptr);

/// The same for a texel-space ray, up to ray.t_max.
inline double first_surface_hit(const HeightField& field, double depth_texels, const Ray& ray, int* cells = nullptr,
                                const HeightPyramid* pyramid = nullptr) {
    return first_surface_hit_lattice(field, depth_texels, texel_to_lattice(ray.x), texel_to_lattice(ray.y), ray.z, ray.d,
                                     ray.t_max, cells, pyramid);
}

}  // namespace reliefdf
