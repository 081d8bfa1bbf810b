#pragma once
/// @file mip_pyramid.h
/// @brief The mip pyramid of a colour texture (Williams 1983), built once by 2x2 box filtering, and
/// its texel and bilinear lookups under a wrap mode. The filters of texture_filter.h read it.
///
/// Coordinate spaces: texture space (s, t) spans one tile per unit, (0, 0) the top-left corner;
/// level texel space of level l has texel (i, j) centred at ((i + 0.5) / w_l, (j + 0.5) / h_l) of
/// texture space. Texture coordinates beyond [0, 1) repeat or clamp by the pyramid's wrap mode.
#include <vector>

#include "reliefdf/runtime/texture/color_image.h"
#include "reliefdf/runtime/wrap.h"

namespace reliefdf {

/// A point in texture space (or, for derivatives, a difference of two).
struct TexCoord {
    double s = 0, t = 0;
};

class MipPyramid {
public:
    /// Level 0 is `image`; level l + 1 halves each side of level l (a side of 1 stays 1), each texel
    /// the mean of the 2x2 (or 2x1) block above it, down to a 1x1 level. Both sides must be powers
    /// of two, so every block is whole (a caller resamples other sizes first, as `reliefdf render`
    /// does with OpenImageIO); throws std::invalid_argument otherwise.
    MipPyramid(ColorImage image, WrapMode wrap);

    int levels() const { return int(levels_.size()); }
    const ColorImage& level(int l) const { return levels_[std::size_t(l)]; }
    WrapMode wrap() const { return wrap_; }

    /// Texel (i, j) of level l for any integers i, j, with the wrap mode applied.
    const Rgb& texel(int l, long i, long j) const {
        const ColorImage& image = levels_[std::size_t(l)];
        return image.at(wrap_index(i, image.width(), wrap_), wrap_index(j, image.height(), wrap_));
    }
    /// The nearest texel of level l to texture-space point st.
    Rgb nearest(int l, TexCoord st) const;
    /// Bilinear interpolation of level l's texel centres at texture-space point st.
    Rgb bilinear(int l, TexCoord st) const;

private:
    std::vector<ColorImage> levels_;
    WrapMode wrap_;
};

}  // namespace reliefdf
