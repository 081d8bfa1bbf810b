// The Gaussian pixel weight's tables (pixel_weight.h).
#include "reliefdf/runtime/texture/pixel_weight.h"

#include <algorithm>

namespace reliefdf {

std::optional<PixelWeight> parse_pixel_weight(std::string_view text) {
    if (text == "exp") return PixelWeight::Exp;
    if (text == "power8") return PixelWeight::Power8;
    if (text == "table") return PixelWeight::QuadraticFormTable;
    if (text == "weight-map") return PixelWeight::WeightMap2D;
    return std::nullopt;
}

std::string_view to_string(PixelWeight weight) {
    switch (weight) {
        case PixelWeight::Exp: return "exp";
        case PixelWeight::Power8: return "power8";
        case PixelWeight::QuadraticFormTable: return "table";
        case PixelWeight::WeightMap2D: return "weight-map";
    }
    return "?";
}

// Each entry holds the weight at the centre of its interval, so nearest lookup errs by at most half
// an interval's change of exp(-2 Q).
const std::array<float, GaussianPixelWeight::kTableSize>& GaussianPixelWeight::table() {
    static const auto entries = [] {
        std::array<float, kTableSize> t{};
        for (int k = 0; k < kTableSize; ++k) t[std::size_t(k)] = float(exact((k + 0.5) / kTableSize));
        return t;
    }();
    return entries;
}

const std::array<float, GaussianPixelWeight::kWeightMapSize * GaussianPixelWeight::kWeightMapSize>&
GaussianPixelWeight::weight_map() {
    static const auto entries = [] {
        std::array<float, kWeightMapSize * kWeightMapSize> t{};
        for (int j = 0; j < kWeightMapSize; ++j)
            for (int i = 0; i < kWeightMapSize; ++i) {
                const double p = (i + 0.5) * 2.0 / kWeightMapSize - 1.0, q = (j + 0.5) * 2.0 / kWeightMapSize - 1.0;
                t[std::size_t(j) * kWeightMapSize + std::size_t(i)] = float(std::max(0.0, exact(p * p + q * q)));
            }
        return t;
    }();
    return entries;
}

}  // namespace reliefdf
