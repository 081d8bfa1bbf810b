#pragma once
// Shared by the benchmarks: the sample maps as the PNGs would load, a median, and the machine header.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "reliefdf/image/height_map_loader.h"
#include "sample_maps.h"

namespace reliefdf::bench {

/// Heights in [0,1] at size x size: a named sample map rendered exactly as data/make_samples.cpp
/// writes it (16-bit quantised, so the bench bakes what the PNG of that size would load as), or an
/// image file, resampled to size x size if it is not already that size.
/// A bench-only map: a plateau pierced by a 4 x 4 grid of round wells (radius 0.06 of the tile)
/// that reach the floor. Baked deep, it is the geometry the refined map is for: cavities whose
/// nearest wall is not what a ray that can enter them meets first.
inline double wells(double u, double v) {
    const double fx = u * 4 - std::floor(u * 4) - 0.5, fy = v * 4 - std::floor(v * 4) - 0.5;
    return std::hypot(fx, fy) * 0.25 < 0.06 ? 0.0 : 1.0;
}

inline std::vector<float> load_heights(const std::string& map, int size) {
    if (map == "wells") {
        std::vector<float> heights(std::size_t(size) * std::size_t(size));
        for (int j = 0; j < size; ++j)
            for (int i = 0; i < size; ++i) heights[std::size_t(j) * size + i] = float(wells((i + 0.5) / size, (j + 0.5) / size));
        return heights;
    }
    if (const auto height = reliefdf::samples::find_sample_map(map)) return reliefdf::samples::render_heights(height, size);
    reliefdf::HeightMapOptions options;
    options.resize = std::pair{size, size};
    return reliefdf::load_height_map(map, options).heights;
}

/// The CPU model as /proc/cpuinfo names it, for the benchmarks' headers.
inline std::string cpu_model() {
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("model name", 0) == 0) {
            const std::size_t colon = line.find(':');
            return colon == std::string::npos ? line : line.substr(line.find_first_not_of(" \t", colon + 1));
        }
    return "unknown CPU";
}

/// The 1, 5 and 15 minute load averages, for the benchmarks' headers (the machine is shared).
inline std::string load_average() {
    std::ifstream in("/proc/loadavg");
    std::string a, b, c;
    in >> a >> b >> c;
    return a + " " + b + " " + c;
}

inline double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace reliefdf::bench
