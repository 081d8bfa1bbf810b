#include "reliefdf/bake/exact_distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>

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
    // Cells from -margin to n-1+margin: with repeat they are the neighbouring tiles, with clamp the
    // flat extension of the border (never nearer than the border itself, but harmless and it makes
    // 1xN maps, which have no cells of their own, well defined).
    const long margin = long(std::ceil(reach)) + 1;
    const long W = field.width(), H = field.height();
    for (long j = -margin; j < H - 1 + margin; ++j)
        for (long i = -margin; i < W - 1 + margin; ++i) {
            const Point p00(i, j, field.sample(i, j)), p10(i + 1, j, field.sample(i + 1, j));
            const Point p01(i, j + 1, field.sample(i, j + 1)), p11(i + 1, j + 1, field.sample(i + 1, j + 1));
            // The diagonal (i,j)-(i+1,j+1), as in HeightField / cell_depth.
            tree_->triangles.emplace_back(p00, p10, p11);
            tree_->triangles.emplace_back(p00, p11, p01);
        }
    tree_->tree.insert(tree_->triangles.cbegin(), tree_->triangles.cend());
    tree_->tree.build();
    tree_->tree.accelerate_distance_queries();
}

ExactSurfaceDistance::~ExactSurfaceDistance() = default;

std::size_t ExactSurfaceDistance::triangle_count() const { return tree_->triangles.size(); }

double ExactSurfaceDistance::distance(double x, double y, double z) const {
    if (z >= field_.depth_at(x, y)) return 0.0;  // inside the solid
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
        for (int i = 0; i < shape.width; ++i) volume[shape.index(i, j, k)] = float(exact.distance(i, j, z));
        const int n = ++done;
        if (progress) progress(n, rows);
    });
    return volume;
}

}  // namespace reliefdf
