#pragma once
// Small height maps for tests: random, smooth and adversarial shapes (heights in [0,1], 1 = top).

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace reliefdf::test {

struct TestMap {
    std::string name;
    int width, height;
    std::vector<float> heights;
};

inline TestMap make_map(std::string name, int w, int h, auto&& fn) {
    TestMap m{std::move(name), w, h, std::vector<float>(std::size_t(w) * h)};
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) m.heights[std::size_t(j) * w + i] = float(fn(i, j));
    return m;
}

inline TestMap random_map(int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    return make_map("random" + std::to_string(seed), w, h, [&](int, int) { return u(rng); });
}

/// Sum of a few random sinusoids, periodic on the tile: smooth terrain.
inline TestMap smooth_map(int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double a[4][4];
    for (auto& row : a)
        for (double& v : row) v = u(rng);
    return make_map("smooth" + std::to_string(seed), w, h, [&](int i, int j) {
        double v = 0.5;
        for (int k = 0; k < 4; ++k)
            v += 0.12 * std::sin(2 * std::numbers::pi * ((1 + k % 2) * i / double(w) + (k / 2) * j / double(h)) + 6.28 * a[k][0]) *
                 (0.5 + a[k][1]);
        return std::clamp(v, 0.0, 1.0);
    });
}

/// Shapes that break distance bakers: spikes, one-texel walls, steps, wrap seams, constants,
/// and degenerate sizes.
inline std::vector<TestMap> adversarial_maps() {
    std::vector<TestMap> maps;
    maps.push_back(make_map("spike", 9, 9, [](int i, int j) { return i == 4 && j == 4 ? 1.0 : 0.0; }));
    maps.push_back(make_map("pit", 9, 9, [](int i, int j) { return i == 4 && j == 4 ? 0.0 : 1.0; }));
    maps.push_back(make_map("spikes", 12, 10, [](int i, int j) { return (i * 7 + j * 3) % 11 == 0 ? 1.0 : 0.1; }));
    maps.push_back(make_map("wall_x", 10, 8, [](int i, int) { return i == 3 ? 1.0 : 0.0; }));
    maps.push_back(make_map("wall_diag", 10, 10, [](int i, int j) { return i == j ? 1.0 : 0.0; }));
    maps.push_back(make_map("wall_antidiag", 10, 10, [](int i, int j) { return i + j == 9 ? 1.0 : 0.0; }));
    maps.push_back(make_map("slot", 10, 9, [](int i, int) { return i == 5 ? 0.0 : 1.0; }));
    maps.push_back(make_map("step", 12, 6, [](int i, int) { return i < 6 ? 0.0 : 1.0; }));
    maps.push_back(make_map("seam_wall", 8, 8, [](int i, int) { return i == 0 ? 1.0 : 0.2; }));
    maps.push_back(make_map("seam_corner", 8, 8, [](int i, int j) { return i == 7 && j == 7 ? 1.0 : 0.0; }));
    maps.push_back(make_map("constant0", 6, 5, [](int, int) { return 0.0; }));
    maps.push_back(make_map("constant1", 6, 5, [](int, int) { return 1.0; }));
    maps.push_back(make_map("constant_half", 5, 6, [](int, int) { return 0.5; }));
    maps.push_back(make_map("one_by_one", 1, 1, [](int, int) { return 0.3; }));
    maps.push_back(make_map("one_by_n", 1, 9, [](int, int j) { return j == 4 ? 1.0 : 0.0; }));
    maps.push_back(make_map("n_by_one", 9, 1, [](int i, int) { return (i % 3) / 2.0; }));
    maps.push_back(make_map("checker", 8, 8, [](int i, int j) { return (i + j) % 2 ? 1.0 : 0.0; }));
    maps.push_back(make_map("ramp", 16, 4, [](int i, int) { return i / 15.0; }));
    return maps;
}

}  // namespace reliefdf::test
