#pragma once
/// @file sample_maps.h
/// @brief The procedural sample height maps, shared by the generator of the PNGs in data/
/// (make_samples.cpp) and the benchmark (bench/), so that the benchmark bakes exactly the relief the
/// committed samples show, at any size. Header-only on purpose: both users are single executables
/// and the functions are small.
///
/// Every map is a function of texture coordinates (u, v) in [0,1) returning a height, tileable
/// (period 1 in u and v); 1 = top of the relief. Deterministic: integer hashing only, no RNG state.

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace reliefdf::samples {

inline double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

/// Integer hash -> [0,1), for lattice noise.
inline double hash01(std::uint32_t x, std::uint32_t y, std::uint32_t seed) {
    std::uint32_t h = x * 374761393u + y * 668265263u + seed * 2246822519u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return double((h ^ (h >> 16)) & 0xffffff) / double(0x1000000);
}

/// Periodic value noise on a `period`-cell lattice, smooth-interpolated.
inline double value_noise(double u, double v, int period, std::uint32_t seed) {
    const double x = u * period, y = v * period;
    const int xi = int(std::floor(x)), yi = int(std::floor(y));
    const double fx = x - xi, fy = y - yi;
    auto at = [&](int i, int j) {
        return hash01(std::uint32_t(((i % period) + period) % period), std::uint32_t(((j % period) + period) % period), seed);
    };
    const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
    const double a = at(xi, yi) + sx * (at(xi + 1, yi) - at(xi, yi));
    const double b = at(xi, yi + 1) + sx * (at(xi + 1, yi + 1) - at(xi, yi + 1));
    return a + sy * (b - a);
}

/// Where (u, v) lies in the running bond of 8 rows of 4 bricks: the brick's row and column, and the
/// distance to its nearest edge (in texels at 256^2).
struct BrickCell {
    int row = 0, col = 0;
    double edge = 0;
};
inline BrickCell brick_cell(double u, double v) {
    const double rows = 8, cols = 4;
    const double y = v * rows;
    const int row = int(std::floor(y));
    const double x = u * cols + (row % 2 ? 0.5 : 0.0);
    const double fx = x - std::floor(x), fy = y - row;
    return {row, int(std::floor(x)) % int(cols), std::min({fx, 1 - fx, fy, 1 - fy}) * 32.0};
}

/// Running-bond bricks with bevelled edges and mortar grooves: steps and walls.
inline double bricks(double u, double v) {
    const double edge = brick_cell(u, v).edge;
    const double bevel = smoothstep(0.6, 2.5, edge);
    const double grain = 0.04 * value_noise(u, v, 32, 7);
    return 0.15 + 0.8 * bevel - grain * bevel;
}

/// fBm terrain: smooth hills with detail.
inline double rocks(double u, double v) {
    double h = 0, amp = 0.5, total = 0;
    for (int octave = 0, period = 4; octave < 5; ++octave, period *= 2, amp *= 0.5) {
        h += amp * value_noise(u, v, period, 11 + octave);
        total += amp;
    }
    return std::clamp((h / total - 0.5) * 1.6 + 0.5, 0.0, 1.0);
}

/// Rounded studs on a grid: isolated bumps with steep flanks.
inline double studs(double u, double v) {
    const double n = 6;
    const double fx = u * n - std::floor(u * n) - 0.5, fy = v * n - std::floor(v * n) - 0.5;
    const double r = std::sqrt(fx * fx + fy * fy) / 0.35;
    return r < 1 ? 0.1 + 0.9 * std::sqrt(1 - r * r) : 0.1;
}

/// Wind ripples: smooth periodic waves of two wavelengths.
inline double dunes(double u, double v) {
    const double a = std::sin(2 * std::numbers::pi * (3 * u + 1 * v)), b = std::sin(2 * std::numbers::pi * (1 * u - 5 * v) + 1.3);
    return 0.5 + 0.3 * a + 0.15 * b;
}

using HeightFunction = double (*)(double, double);

struct SampleMap {
    std::string_view name;  ///< Also the PNG's base name in data/.
    HeightFunction height;
};

/// In the order make_samples writes them.
inline constexpr std::array<SampleMap, 4> kSampleMaps{{{"bricks", bricks}, {"rocks", rocks}, {"studs", studs}, {"dunes", dunes}}};

/// nullptr when `name` is not a sample map.
inline HeightFunction find_sample_map(std::string_view name) {
    for (const auto& map : kSampleMaps)
        if (map.name == name) return map.height;
    return nullptr;
}

/// The map at the texel centres of a size x size tile (row-major, row 0 = v near 0), quantised to
/// 16 bits exactly as the PNGs in data/ store it, so that an in-memory map can equal the generated
/// file of that size (heights = value * (1.0f / 65535), as OpenImageIO converts them on reading).
inline std::vector<std::uint16_t> render_u16(HeightFunction height, int size) {
    std::vector<std::uint16_t> pixels(std::size_t(size) * std::size_t(size));
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
            const double h = std::clamp(height((i + 0.5) / size, (j + 0.5) / size), 0.0, 1.0);
            pixels[std::size_t(j) * std::size_t(size) + std::size_t(i)] = std::uint16_t(std::lround(h * 65535.0));
        }
    return pixels;
}

/// The same map as heights in [0, 1], exactly as loading the 16-bit PNG of that size gives them:
/// OpenImageIO turns uint16 into float by multiplying with the reciprocal (not dividing), and so does
/// this, so that the heights are bit-identical to the file's, not just within an ulp.
inline std::vector<float> render_heights(HeightFunction height, int size) {
    const std::vector<std::uint16_t> pixels = render_u16(height, size);
    constexpr float kScale = 1.0f / 65535.0f;
    std::vector<float> heights(pixels.size());
    std::transform(pixels.begin(), pixels.end(), heights.begin(), [](std::uint16_t p) { return float(p) * kScale; });
    return heights;
}

/// An sRGB-encoded colour in [0, 1]^3.
struct SampleColor {
    double r = 0, g = 0, b = 0;
};

/// Colour textures for the filter comparisons (reliefdf render --color): high-frequency content
/// that shows aliasing and blur.
/// A 16 x 16 black-and-white checkerboard.
inline SampleColor checker_color(double u, double v) {
    const int parity = (int(std::floor(u * 16)) + int(std::floor(v * 16))) & 1;
    return parity ? SampleColor{0.95, 0.95, 0.95} : SampleColor{0.05, 0.05, 0.05};
}

/// The bricks map's layout in colour: each brick its own shade of red, the mortar grooves light grey.
inline SampleColor bricks_color(double u, double v) {
    const BrickCell cell = brick_cell(u, v);
    if (cell.edge < 1.2) return {0.78, 0.76, 0.70};
    const double shade = 0.75 + 0.25 * hash01(std::uint32_t(cell.col), std::uint32_t(cell.row), 3);
    const double grain = 0.1 * value_noise(u, v, 64, 5);
    return {shade * (0.72 - grain), shade * (0.26 - 0.5 * grain), shade * (0.18 - 0.5 * grain)};
}

/// Rows of "RELIEF" in a 5 x 7 pixel font, dark on light: thin strokes and sharp corners.
inline SampleColor text_color(double u, double v) {
    // One glyph per letter, rows top to bottom, bit 4 = leftmost column.
    static constexpr std::array<std::array<std::uint8_t, 7>, 6> kGlyphs{{
        {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11},  // R
        {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f},  // E
        {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f},  // L
        {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e},  // I
        {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f},  // E
        {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10},  // F
    }};
    // 8 lines of 6 letters per tile; each letter cell 6 x 9 font pixels (a column and two rows of space).
    const double cx = u * 6, cy = v * 8;
    const int letter = int(std::floor(cx)) % 6, line = int(std::floor(cy));
    const int px = int(std::floor((cx - std::floor(cx)) * 6)), py = int(std::floor((cy - std::floor(cy)) * 9)) - 1;
    const int shifted = (letter + line) % 6;  // each line starts one letter later
    const bool ink = px < 5 && py >= 0 && py < 7 && (kGlyphs[std::size_t(shifted)][std::size_t(py)] >> (4 - px) & 1);
    return ink ? SampleColor{0.08, 0.10, 0.30} : SampleColor{0.93, 0.90, 0.80};
}

using ColorFunction = SampleColor (*)(double, double);

struct SampleTexture {
    std::string_view name;  ///< Also the PNG's base name in data/.
    ColorFunction color;
};

inline constexpr std::array<SampleTexture, 3> kSampleTextures{{{"checker_color", checker_color}, {"bricks_color", bricks_color}, {"text_color", text_color}}};

/// The texture at the texel centres of a size x size tile as 8-bit sRGB, interleaved RGB.
inline std::vector<std::uint8_t> render_rgb8(ColorFunction color, int size) {
    std::vector<std::uint8_t> pixels(std::size_t(size) * std::size_t(size) * 3);
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
            const SampleColor c = color((i + 0.5) / size, (j + 0.5) / size);
            std::uint8_t* p = &pixels[(std::size_t(j) * std::size_t(size) + std::size_t(i)) * 3];
            p[0] = std::uint8_t(std::lround(std::clamp(c.r, 0.0, 1.0) * 255));
            p[1] = std::uint8_t(std::lround(std::clamp(c.g, 0.0, 1.0) * 255));
            p[2] = std::uint8_t(std::lround(std::clamp(c.b, 0.0, 1.0) * 255));
        }
    return pixels;
}

}  // namespace reliefdf::samples
