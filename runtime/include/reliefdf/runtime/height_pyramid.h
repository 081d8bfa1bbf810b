#pragma once
/// @file height_pyramid.h
/// @brief The highest point of the surface over blocks of 2^l x 2^l lattice cells, for every level l
/// ("maximum mipmaps": A. Tevs, I. Ihrke, H.-P. Seidel, "Maximum Mipmaps for Fast, Accurate, and
/// Scalable Dynamic Height Field Rendering", I3D 2008). In depth terms it stores the least depth of
/// the samples a block's cells touch, so a ray that stays shallower than that across a block cannot
/// meet the surface inside it, and the exact cell walk (surface_hit.h) can skip the block in one
/// fetch. About a third of the height field in memory.
#include <vector>

#include "reliefdf/runtime/height_field.h"

namespace reliefdf {

class HeightPyramid {
public:
    /// Level 0 holds, per lattice cell of one tile, the least of its four corner samples (wrapped as
    /// the field wraps); level l + 1 the least of 2 x 2 blocks of level l (the last row and column
    /// of a level may cover fewer). Cells per tile: width x height with repeat (the last cell joins
    /// the border samples to the first), (width - 1) x (height - 1) with clamp, where the flat
    /// extension beyond the border is left to the cell walk.
    explicit HeightPyramid(const HeightField& field);

    /// Lattice cells per tile row and column (0 when a clamp field is one sample wide or high).
    int cells_x() const { return cells_x_; }
    int cells_y() const { return cells_y_; }
    /// Levels, the cells themselves included (0 for an empty pyramid).
    int levels() const { return int(levels_.size()); }
    /// Blocks of level l along x and y: ceil(cells / 2^l).
    int blocks_x(int level) const { return levels_[std::size_t(level)].width; }
    int blocks_y(int level) const { return levels_[std::size_t(level)].height; }
    /// The least sample depth over block (bi, bj) of `level`, 0 <= bi < blocks_x(level), likewise bj.
    float min_depth(int level, int bi, int bj) const {
        const Level& l = levels_[std::size_t(level)];
        return l.depth[std::size_t(bj) * std::size_t(l.width) + std::size_t(bi)];
    }

private:
    struct Level {
        int width = 0, height = 0;
        std::vector<float> depth;
    };
    int cells_x_ = 0, cells_y_ = 0;
    std::vector<Level> levels_;
};

}  // namespace reliefdf
