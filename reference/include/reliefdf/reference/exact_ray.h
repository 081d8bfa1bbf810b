#pragma once
/// @file exact_ray.h
/// @brief First intersection of a ray with the triangulated, tiled height field (CGAL AABB tree,
/// exact predicates): the ground truth the refined baker and the runtime tracers are tested against.
#include <limits>
#include <memory>

#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/ray.h"

namespace reliefdf {

class ExactRayCaster {
public:
    /// `reach`: the largest horizontal distance (texels) from the tile a query ray may travel before
    /// its hit; the surface is tiled (repeat) or border-extended (clamp) that far.
    ExactRayCaster(const HeightField& field, double reach);
    ~ExactRayCaster();
    ExactRayCaster(const ExactRayCaster&) = delete;
    ExactRayCaster& operator=(const ExactRayCaster&) = delete;

    /// Distance along the unit direction `d` from the origin (lattice-space x, y; depth z) to the
    /// first point of the solid: 0 when the origin is in it, +inf when the ray leaves the tiled
    /// region without a hit (or exits through the top plane).
    double first_hit_lattice(double x, double y, double z, const Direction& d) const;
    /// The same for a texel-space ray: +inf also when the hit lies beyond ray.t_max.
    double first_hit(const Ray& ray) const {
        const double t = first_hit_lattice(texel_to_lattice(ray.x), texel_to_lattice(ray.y), ray.z, ray.d);
        return t <= ray.t_max ? t : std::numeric_limits<double>::infinity();
    }

private:
    struct Tree;
    const HeightField& field_;
    std::unique_ptr<Tree> tree_;
};

}  // namespace reliefdf
