#pragma once
/// @file exact_distance.h
/// @brief Reference distances to the triangulated height field with a CGAL AABB tree — the slow,
/// exact path (`reliefdf bake --exact`) the fast baker is verified against.

#include <functional>
#include <memory>
#include <vector>

#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf {

/// Exact distance from points (lattice x, y; depth z) to the relief solid: 0 at or below the surface,
/// else the distance to the nearest surface triangle, across tile seams for WrapMode::Repeat.
class ExactSurfaceDistance {
public:
    /// `reach`: the largest distance queried; triangles are tiled that far beyond the tile.
    ExactSurfaceDistance(const HeightField& field, double reach);
    ~ExactSurfaceDistance();
    ExactSurfaceDistance(const ExactSurfaceDistance&) = delete;
    ExactSurfaceDistance& operator=(const ExactSurfaceDistance&) = delete;

    /// At lattice-space (x, y) and depth z (ray.h).
    double distance_lattice(double x, double y, double z) const;
    std::size_t triangle_count() const;

private:
    struct Tree;
    const HeightField& field_;
    std::unique_ptr<Tree> tree_;
};

/// The Donnelly map computed exactly, voxel by voxel (multithreaded; slow: for verification).
/// `progress` (optional) is called with (rows done, total rows) from any thread.
std::vector<float> bake_donnelly_exact(const HeightField& field, const VolumeShape& shape,
                                       const std::function<void(int, int)>& progress = {});

}  // namespace reliefdf
