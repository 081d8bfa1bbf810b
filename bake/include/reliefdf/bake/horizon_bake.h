#pragma once
/// @file horizon_bake.h
/// @brief Bakes a horizon map (reliefdf/runtime/horizon_map.h) from a height field: for every sample and
/// stored azimuth, the exact horizon of the triangulated surface along that azimuth.
#include <functional>

#include "reliefdf/runtime/angles.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/horizon_map.h"

namespace reliefdf {

struct HorizonOptions {
    int sectors = 16;                             ///< stored azimuths, kMinHorizonSectors to kMaxHorizonSectors
    double min_elevation_deg = 2;                 ///< queries below this elevation are left to the tracer
    std::function<void(int, int)> progress = {};  ///< (rows done, rows), from any thread; optional
};

/// @brief The tangent of the horizon's elevation seen from sample (i, j) along azimuth `phi`
/// (radians, texel space), at least 0.
/// @note Along a ray the surface's depth is linear between the crossings of the lattice lines
/// u = k, v = k and the cells' split diagonals u - v = k, and (d0 - d(t)) / t is monotone on each such
/// piece, so its maximum is at a crossing: evaluating every crossing gives the exact horizon. The walk
/// stops where even the highest sample could not rise above max(horizon so far, tan(min elevation)).
double horizon_tangent(const HeightField& field, long i, long j, double phi, double min_tan);

/// The horizon map of `field`, every sample and azimuth (TBB over rows). Throws std::invalid_argument
/// for a sector count outside [kMinHorizonSectors, kMaxHorizonSectors] or a min elevation outside (0, 90) degrees.
HorizonMap bake_horizon_map(const HeightField& field, const HorizonOptions& options = {});

}  // namespace reliefdf
