#include "reliefdf/reference/exact_distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>

#include "tiled_triangles.h"

namespace reliefdf {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using TriangleList = std::vector<Triangle>;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleList::const_iterator>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

struct ExactSurfaceDistance::Tree {
    TriangleList triangles;
    AabbTree tree;
};

ExactSurfaceDistance::ExactSurfaceDistance(const HeightField& field, double reach)
    : field_(field), tree_(std::make_unique<Tree>()) {
    detail::append_tiled_triangles<Kernel>(field, reach, tree_->triangles);
    tree_->tree.insert(tree_->triangles.cbegin(), tree_->triangles.cend());
    tree_->tree.build();
    tree_->tree.accelerate_distance_queries();
}

ExactSurfaceDistance::~ExactSurfaceDistance() = default;

std::size_t ExactSurfaceDistance::triangle_count() const { return tree_->triangles.size(); }

double ExactSurfaceDistance::distance_lattice(double x, double y, double z) const {
    if (z >= field_.depth_at_lattice(x, y)) return 0.0;  // inside the solid
    return std::sqrt(tree_->tree.squared_distance(Point(x, y, z)));
}

std::vector<float> bake_donnelly_exact(const HeightField& field, const VolumeShape& shape,
                                       const std::function<void(int, int)>& progress) {
    const ExactSurfaceDistance exact(field, shape.depth_texels);
    std::vector<float> volume(shape.voxel_count());
    const int rows = shape.slices * shape.height;
    std::atomic<int> done{0};
    tbb::parallel_for(0, rows, [&](int row) {
        const int k = row / shape.height, j = row % shape.height;
        const double z = shape.slice_depth(k);
        for (int i = 0; i < shape.width; ++i) volume[shape.index(i, j, k)] = float(exact.distance_lattice(i, j, z));
        const int n = ++done;
        if (progress) progress(n, rows);
    });
    return volume;
}

}  // namespace reliefdf
