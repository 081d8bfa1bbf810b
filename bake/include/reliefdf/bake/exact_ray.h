#pragma once
/// @file exact_ray.h
/// @brief First intersection of a ray with the triangulated, tiled height field (CGAL AABB tree,
/// exact predicates): the ground truth the refined baker and the runtime tracers are tested against.
#include <memory>

#include "reliefdf/height_field.h"
#include "reliefdf/direction_bins.h"
#include "reliefdf/ray.h"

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
    /// The same from a texel-space ray's origin (its t_max is not applied: the reference looks as far as `reach`).
    double first_hit(const Ray& ray) const {
        return first_hit_lattice(texel_to_lattice(ray.x), texel_to_lattice(ray.y), ray.z, ray.d);
    }

private:
    struct Tree;
    const HeightField& field_;
    std::unique_ptr<Tree> tree_;
};

}  // namespace reliefdf
