// Accuracy of the fast Donnelly bake against the CGAL exact path on the sample maps in data/:
// underestimate (exact - fast) over the voxels outside the solid, and the largest overestimate
// (which must stay within float slack). Prints a Markdown table.
// Usage: reliefdf_bench_accuracy DATA_DIR [--slices D] [--depth R] [--size N]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "reliefdf/bake/donnelly_distance.h"
#include "reliefdf/reference/exact_distance.h"
#include "reliefdf/image/height_map_loader.h"

int main(int argc, char** argv) {
    using namespace reliefdf;
    CLI::App app{"Accuracy of the fast Donnelly bake against the CGAL exact distances"};
    std::string data_dir;
    std::vector<std::string> maps{"bricks", "rocks", "studs", "dunes"};
    std::vector<int> slices{16};
    double depth = 16;
    int size = 256;
    std::vector<int> subdivisions{1};
    std::vector<double> interpolations{reliefdf::DonnellyOptions{}.interpolate_slices_up_to};
    app.add_option("data_dir", data_dir, "Directory holding the sample PNGs")->required();
    app.add_option("--maps", maps, "Sample map names");
    app.add_option("--slices", slices, "Slice counts D to test");
    app.add_option("--depth", depth, "Relief depth R in texels");
    app.add_option("--size", size, "Resample the maps to SIZE x SIZE");
    app.add_option("--subdivision", subdivisions, "Lattice subdivisions s to test (DonnellyOptions::lateral_subdivision)");
    app.add_option("--interpolate-slices", interpolations,
                   "DonnellyOptions::interpolate_slices_up_to values to test (0 = bake every slice)");
    CLI11_PARSE(app, argc, argv);

    std::printf("| map | volume | R/D (texels) | s | interp. | outside voxels | mean under | p99 under | max under | max over | exact (<1e-4) | fast s | exact s |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const std::string& name : maps) {
        HeightMapOptions load;
        load.resize = std::pair{size, size};
        const HeightMap map = load_height_map(data_dir + "/" + name + ".png", load);
        const HeightField field(map.width, map.height, heights_to_depths(map.heights, depth, false), WrapMode::Repeat);
        for (int d : slices) {
            const VolumeShape shape{map.width, map.height, d, depth};
            const auto te0 = std::chrono::steady_clock::now();
            const auto exact = bake_donnelly_exact(field, shape);
            const double exact_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - te0).count();
            for (int sub : subdivisions)
                for (double interp : interpolations) {
                    DonnellyOptions options;
                    options.lateral_subdivision = sub;
                    options.interpolate_slices_up_to = interp;
                    const auto t0 = std::chrono::steady_clock::now();
                    const auto fast = bake_donnelly(field, shape, options);
                    const double fast_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                    std::vector<double> under;
                    double max_over = -1e30;
                    std::size_t exact_count = 0;
                    for (std::size_t v = 0; v < fast.size(); ++v) {
                        max_over = std::max(max_over, double(fast[v]) - exact[v]);
                        if (exact[v] <= 0) continue;
                        under.push_back(double(exact[v]) - fast[v]);
                        if (std::abs(under.back()) < 1e-4) ++exact_count;
                    }
                    std::sort(under.begin(), under.end());
                    double sum = 0;
                    for (double u : under) sum += u;
                    const std::size_t n = under.size();
                    std::printf("| %s | %dx%dx%d | %.3g | %d | %s | %zu | %.4f | %.4f | %.4f | %.1e | %.1f%% | %.2f | %.1f |\n", name.c_str(),
                                shape.width, shape.height, d, depth / d, sub,
                                shape.slice_thickness() <= interp ? "yes" : "no", n, n ? sum / double(n) : 0.0,
                                n ? under[std::min(n - 1, std::size_t(0.99 * double(n)))] : 0.0, n ? under.back() : 0.0,
                                std::max(0.0, max_over), n ? 100.0 * double(exact_count) / double(n) : 100.0,
                                fast_s, exact_s);
                    std::fflush(stdout);
                }
        }
    }
    return 0;
}
