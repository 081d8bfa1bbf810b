#pragma once
/// @file color_image.h
/// @brief A linear RGB float image: the colour texture the filters read (texture_filter.h).
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace reliefdf {

struct Rgb {
    float r = 0, g = 0, b = 0;
};

inline Rgb operator+(Rgb a, Rgb b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
inline Rgb operator*(Rgb a, float k) { return {a.r * k, a.g * k, a.b * k}; }
inline bool operator==(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

class ColorImage {
public:
    /// `pixels` holds width * height values, row-major (row 0 first, column fastest). Throws
    /// std::invalid_argument for an empty shape or a pixel count that does not match it.
    ColorImage(int width, int height, std::vector<Rgb> pixels) : width_(width), height_(height), pixels_(std::move(pixels)) {
        if (width <= 0 || height <= 0)
            throw std::invalid_argument("colour image: empty shape " + std::to_string(width) + "x" + std::to_string(height));
        if (pixels_.size() != std::size_t(width) * std::size_t(height))
            throw std::invalid_argument("colour image: " + std::to_string(pixels_.size()) + " pixels for " +
                                        std::to_string(width) + "x" + std::to_string(height));
    }

    int width() const { return width_; }
    int height() const { return height_; }
    const std::vector<Rgb>& pixels() const { return pixels_; }
    /// Pixel (i, j), 0 <= i < width, 0 <= j < height.
    const Rgb& at(long i, long j) const { return pixels_[std::size_t(j) * std::size_t(width_) + std::size_t(i)]; }

private:
    int width_, height_;
    std::vector<Rgb> pixels_;
};

}  // namespace reliefdf
