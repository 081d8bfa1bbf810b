#pragma once
/// @file ray.h
/// @brief The two coordinate spaces every tool shares, and a ray in texel space.
///
/// **Texel space** (TS): x, y in texels with texel (and voxel) (i, j) centred at (i + 0.5, j + 0.5);
/// z = depth below the top plane in texels (0 at the top, R at the floor). View rays, volume
/// lookups (VolumeSampler), TraceHit and the .vdb transform use it.
///
/// **Lattice space** (LS): the same x, y shifted so that height sample (i, j) sits at the integer
/// point (i, j); z is unchanged. The triangulated surface lives there: HeightField,
/// first_surface_hit_lattice, and the CGAL references (ExactRayCaster, ExactSurfaceDistance).
/// Functions taking lattice coordinates say so in their names; everything else is texel space.
#include <limits>

#include "reliefdf/runtime/direction_bins.h"

namespace reliefdf {

/// Texel-space coordinate of a lattice-space one along x or y (and the reverse).
constexpr double lattice_to_texel(double lattice) { return lattice + 0.5; }
constexpr double texel_to_lattice(double texel) { return texel - 0.5; }

/// A ray in texel space: origin (x, y, z), unit direction d, parameter range [0, t_max].
struct Ray {
    double x = 0, y = 0, z = 0;
    Direction d;
    double t_max = std::numeric_limits<double>::infinity();

    /// The view ray entering the top plane at texel (x, y).
    static Ray entering(double x, double y, const Direction& d) { return {x, y, 0.0, d}; }
    /// The point at parameter t, as a ray starting there (same direction, the rest of the range).
    Ray advanced(double t) const { return {x + t * d.x, y + t * d.y, z + t * d.z, d, t_max - t}; }
};

}  // namespace reliefdf
