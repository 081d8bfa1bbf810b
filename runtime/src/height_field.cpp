#include "reliefdf/runtime/height_field.h"

#include <algorithm>
#include <stdexcept>

namespace reliefdf {

HeightField::HeightField(int width, int height, std::vector<float> depth, WrapMode wrap)
    : width_(width), height_(height), wrap_(wrap), depth_(std::move(depth)) {
    if (width_ < 1 || height_ < 1 || depth_.size() != std::size_t(width_) * std::size_t(height_))
        throw std::invalid_argument("HeightField: sample count does not match width*height");
    auto [lo, hi] = std::minmax_element(depth_.begin(), depth_.end());
    min_depth_ = *lo;
    max_depth_ = *hi;
}

double HeightField::depth_at_lattice(double u, double v) const {
    if (wrap_ == WrapMode::Clamp) {
        // Flat beyond the border: the clamped point has the same depth.
        u = std::clamp(u, 0.0, double(width_ - 1));
        v = std::clamp(v, 0.0, double(height_ - 1));
    }
    const double fu = std::floor(u), fv = std::floor(v);
    const long i = long(fu), j = long(fv);
    return cell_depth(sample(i, j), sample(i + 1, j), sample(i, j + 1), sample(i + 1, j + 1), u - fu, v - fv);
}

}  // namespace reliefdf
