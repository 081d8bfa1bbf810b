#pragma once
/// @file height_field.h
/// @brief The relief surface every tool agrees on: depth samples at texel centres, triangulated.
///
/// Lattice space (ray.h): sample (i, j) sits at lattice point (i, j), i.e. texel-space (i+0.5, j+0.5).
/// Each lattice cell [i,i+1]x[j,j+1] is split on the diagonal from (i,j) to (i+1,j+1); the surface is
/// the piecewise-linear interpolant on those triangles. Depth is measured downward from the top
/// plane in texels (0 = top of the relief, R = floor). Repeat tiles the samples; clamp extends the
/// border samples outward (the surface is then flat beyond the border).

#include <cmath>
#include <cstddef>
#include <vector>

#include "reliefdf/runtime/ray.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf {

class HeightField {
public:
    /// `depth` holds width*height depths in texels, row-major (j-major, i fastest).
    HeightField(int width, int height, std::vector<float> depth, WrapMode wrap);

    int width() const { return width_; }
    int height() const { return height_; }
    WrapMode wrap() const { return wrap_; }
    const std::vector<float>& depths() const { return depth_; }
    float min_depth() const { return min_depth_; }
    float max_depth() const { return max_depth_; }

    /// Sample depth at any integer lattice point, with the wrap mode applied.
    float sample(long i, long j) const { return depth_[std::size_t(wrap_y(j)) * width_ + wrap_x(i)]; }

    /// Depth of the triangulated surface at lattice-space (u, v); any real u, v.
    double depth_at_lattice(double u, double v) const;
    /// The same at texel-space (x, y).
    double depth_at_texel(double x, double y) const { return depth_at_lattice(texel_to_lattice(x), texel_to_lattice(y)); }

    long wrap_x(long i) const { return wrap_index(i, width_, wrap_); }
    long wrap_y(long j) const { return wrap_index(j, height_, wrap_); }

private:
    int width_, height_;
    WrapMode wrap_;
    std::vector<float> depth_;
    float min_depth_ = 0, max_depth_ = 0;
};

/// Depth on the triangle pair of one cell, local coordinates fx, fy in [0,1]; corners d00=(0,0),
/// d10=(1,0), d01=(0,1), d11=(1,1). The split diagonal runs from (0,0) to (1,1).
inline double cell_depth(double d00, double d10, double d01, double d11, double fx, double fy) {
    return fx >= fy ? d00 + fx * (d10 - d00) + fy * (d11 - d10)
                    : d00 + fy * (d01 - d00) + fx * (d11 - d01);
}

}  // namespace reliefdf
