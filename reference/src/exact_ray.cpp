#include "reliefdf/reference/exact_ray.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>
#include <limits>
#include <vector>

#include "tiled_triangles.h"

namespace reliefdf {

// Exact predicates: a ray through an edge or vertex is never missed by both triangles.
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using TriangleList = std::vector<Triangle>;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleList::const_iterator>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

struct ExactRayCaster::Tree {
    TriangleList triangles;
    AabbTree tree;
};

ExactRayCaster::ExactRayCaster(const HeightField& field, double reach) : field_(field), tree_(std::make_unique<Tree>()) {
    detail::append_tiled_triangles<Kernel>(field, reach, tree_->triangles);
    tree_->tree.insert(tree_->triangles.cbegin(), tree_->triangles.cend());
    tree_->tree.build();
}

ExactRayCaster::~ExactRayCaster() = default;

double ExactRayCaster::first_hit_lattice(double x, double y, double z, const Direction& d) const {
    if (z >= field_.depth_at_lattice(x, y)) return 0.0;
    const Point origin(x, y, z);
    const auto hit = tree_->tree.first_intersection(Kernel::Ray_3(origin, Kernel::Vector_3(d.x, d.y, d.z)));
    if (!hit) return std::numeric_limits<double>::infinity();
    if (const Point* p = boost::get<Point>(&hit->first)) return std::sqrt(CGAL::to_double(CGAL::squared_distance(origin, *p)));
    // A segment: the ray runs inside a triangle's plane; it meets the surface at the nearer end.
    const auto& s = boost::get<Kernel::Segment_3>(hit->first);
    return std::sqrt(std::min(CGAL::to_double(CGAL::squared_distance(origin, s.source())),
                              CGAL::to_double(CGAL::squared_distance(origin, s.target()))));
}

}  // namespace reliefdf
