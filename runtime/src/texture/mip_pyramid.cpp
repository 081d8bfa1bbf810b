// The mip pyramid (mip_pyramid.h).
#include "reliefdf/runtime/texture/mip_pyramid.h"

#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>

namespace reliefdf {
namespace {

ColorImage half_size(const ColorImage& above) {
    const int w = std::max(1, above.width() / 2), h = std::max(1, above.height() / 2);
    const int bx = above.width() / w, by = above.height() / h;  // 2, or 1 for a side already 1
    const float k = 1.0f / float(bx * by);
    std::vector<Rgb> pixels(std::size_t(w) * std::size_t(h));
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            Rgb sum;
            for (int dj = 0; dj < by; ++dj)
                for (int di = 0; di < bx; ++di) sum = sum + above.at(i * bx + di, j * by + dj);
            pixels[std::size_t(j) * std::size_t(w) + std::size_t(i)] = sum * k;
        }
    return ColorImage(w, h, std::move(pixels));
}

}  // namespace

MipPyramid::MipPyramid(ColorImage image, WrapMode wrap) : wrap_(wrap) {
    if (!std::has_single_bit(unsigned(image.width())) || !std::has_single_bit(unsigned(image.height())))
        throw std::invalid_argument("mip pyramid: sides must be powers of two, not " + std::to_string(image.width()) +
                                    "x" + std::to_string(image.height()));
    levels_.push_back(std::move(image));
    while (levels_.back().width() > 1 || levels_.back().height() > 1) levels_.push_back(half_size(levels_.back()));
}

Rgb MipPyramid::nearest(int l, TexCoord st) const {
    const ColorImage& image = level(l);
    return texel(l, long(std::floor(st.s * image.width())), long(std::floor(st.t * image.height())));
}

Rgb MipPyramid::bilinear(int l, TexCoord st) const {
    const ColorImage& image = level(l);
    const double x = st.s * image.width() - 0.5, y = st.t * image.height() - 0.5;
    const double x0 = std::floor(x), y0 = std::floor(y);
    const float fx = float(x - x0), fy = float(y - y0);
    const long i = long(x0), j = long(y0);
    return (texel(l, i, j) * (1 - fx) + texel(l, i + 1, j) * fx) * (1 - fy) +
           (texel(l, i, j + 1) * (1 - fx) + texel(l, i + 1, j + 1) * fx) * fy;
}

}  // namespace reliefdf
