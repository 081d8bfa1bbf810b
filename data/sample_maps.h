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

/// Running-bond bricks with bevelled edges and mortar grooves: steps and walls.
inline double bricks(double u, double v) {
    const double rows = 8, cols = 4;
    const double y = v * rows;
    const int row = int(std::floor(y));
    const double x = u * cols + (row % 2 ? 0.5 : 0.0);
    const double fx = x - std::floor(x), fy = y - row;
    const double edge = std::min({fx, 1 - fx, fy, 1 - fy}) * 32.0;  // in texels-ish at 256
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
inline constexpr std::array<SampleMap, 4> kSampleMaps{{
    {"bricks", bricks}, {"rocks", rocks}, {"studs", studs}, {"dunes", dunes}}};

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

}  // namespace reliefdf::samples
