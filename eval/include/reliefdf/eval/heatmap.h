#pragma once
/// @file heatmap.h
/// @brief Fetch counts of a method over a perspective view of the tile, pixel by pixel.
#include <vector>

#include "reliefdf/eval/methods.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf::eval {

/// The side of the view, pixels.
constexpr int kHeatmapSize = 256;

/// Fetch counts (steps plus the exact finish's cells; the baselines' reads) of a perspective view of
/// the tile (TileCamera: 45 degrees up, 30 around, looking at its centre); every pixel's ray is
/// traced from where it enters the top plane, by the method's converge-mode trace. Row-major,
/// kHeatmapSize², -1 for the pixels whose ray misses the tile.
std::vector<int> heatmap_fetches(const Trace& trace, const VolumeShape& shape);

}  // namespace reliefdf::eval
