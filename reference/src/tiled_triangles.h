#pragma once
// The triangulated height field as CGAL triangles, for the exact reference paths (distances and ray
// hits), each with its own kernel.
#include <cmath>
#include <vector>

#include "reliefdf/runtime/height_field.h"

namespace reliefdf::detail {

/// Appends the two triangles of every cell from -margin to n-1+margin, margin = ceil(reach) + 1:
/// with repeat the neighbouring tiles, with clamp the flat extension of the border (never nearer
/// than the border itself, and it makes 1xN maps, which have no cells of their own, well defined).
/// The split diagonal is (i,j)-(i+1,j+1), as in HeightField.
template <class Kernel>
void append_tiled_triangles(const HeightField& field, double reach, std::vector<typename Kernel::Triangle_3>& out) {
    using Point = typename Kernel::Point_3;
    const long margin = long(std::ceil(reach)) + 1;
    const long W = field.width(), H = field.height();
    for (long j = -margin; j < H - 1 + margin; ++j)
        for (long i = -margin; i < W - 1 + margin; ++i) {
            const Point p00(i, j, field.sample(i, j)), p10(i + 1, j, field.sample(i + 1, j));
            const Point p01(i, j + 1, field.sample(i, j + 1)), p11(i + 1, j + 1, field.sample(i + 1, j + 1));
            out.emplace_back(p00, p10, p11);
            out.emplace_back(p00, p11, p01);
        }
}

}  // namespace reliefdf::detail
