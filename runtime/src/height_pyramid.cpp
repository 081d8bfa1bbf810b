#include "reliefdf/runtime/height_pyramid.h"

#include <algorithm>

namespace reliefdf {

HeightPyramid::HeightPyramid(const HeightField& field) {
    const bool repeat = field.wrap() == WrapMode::Repeat;
    cells_x_ = repeat ? field.width() : field.width() - 1;
    cells_y_ = repeat ? field.height() : field.height() - 1;
    if (cells_x_ < 1 || cells_y_ < 1) {
        cells_x_ = cells_y_ = 0;
        return;
    }
    Level cells{cells_x_, cells_y_, std::vector<float>(std::size_t(cells_x_) * std::size_t(cells_y_))};
    for (int j = 0; j < cells_y_; ++j)
        for (int i = 0; i < cells_x_; ++i)
            cells.depth[std::size_t(j) * std::size_t(cells_x_) + std::size_t(i)] =
                std::min({field.sample(i, j), field.sample(i + 1, j), field.sample(i, j + 1), field.sample(i + 1, j + 1)});
    levels_.push_back(std::move(cells));
    while (levels_.back().width > 1 || levels_.back().height > 1) {
        const Level& fine = levels_.back();
        Level coarse{(fine.width + 1) / 2, (fine.height + 1) / 2, {}};
        coarse.depth.resize(std::size_t(coarse.width) * std::size_t(coarse.height));
        for (int j = 0; j < coarse.height; ++j)
            for (int i = 0; i < coarse.width; ++i) {
                float least = fine.depth[std::size_t(2 * j) * std::size_t(fine.width) + std::size_t(2 * i)];
                for (int dj = 0; dj < 2; ++dj)
                    for (int di = 0; di < 2; ++di)
                        if (2 * i + di < fine.width && 2 * j + dj < fine.height)
                            least = std::min(least, fine.depth[std::size_t(2 * j + dj) * std::size_t(fine.width) + std::size_t(2 * i + di)]);
                coarse.depth[std::size_t(j) * std::size_t(coarse.width) + std::size_t(i)] = least;
            }
        levels_.push_back(std::move(coarse));
    }
}

}  // namespace reliefdf
