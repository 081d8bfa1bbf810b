// reliefdf_bench_texture_derivatives: perspective-correct texture coordinates and their forward
// differences for every pixel of a frame (texture/rational_linear_map.h), (a) directly, by evaluating
// the rational-linear map three times per pixel, against (b) ScanlineWalker's sequential form with
// the iterative differences (Romanyuk & Dudnyk 2017), timed in the same run on the same view.
//
// Usage: reliefdf_bench_texture_derivatives [--width W] [--height H] [--elevation DEG] [--azimuth DEG] [--repeat K]
//
// One thread. Each pass writes a row of MappedPixel (point and differences) per scanline into a row
// buffer that stays in cache, so both passes pay the same stores and neither is optimised away;
// a checksum of one pixel per row is printed. Before timing, every pixel of the walker is checked
// against the direct form (to float precision); the bench fails if any differs.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bench_support.h"
#include "reliefdf/runtime/angles.h"
#include "reliefdf/runtime/texture/rational_linear_map.h"
#include "reliefdf/runtime/tile_camera.h"

namespace {

using reliefdf::MappedPixel;
using reliefdf::RationalLinearMap;
using reliefdf::ScanlineWalker;

/// Every pixel of row j (centre y = j + 0.5) into `row`, by three evaluations each.
void direct_row(const RationalLinearMap& map, int j, std::vector<MappedPixel>& row) {
    const double y = j + 0.5;
    double x = 0.5;
    for (MappedPixel& p : row) {
        p = reliefdf::map_pixel_direct(map, x, y);
        x += 1;
    }
}

/// The same row by the walker.
void walked_row(const RationalLinearMap& map, int j, std::vector<MappedPixel>& row) {
    ScanlineWalker walker(map, 0.5, j + 0.5);
    for (std::size_t i = 0;;) {
        row[i] = walker.pixel();
        if (++i == row.size()) break;
        walker.advance();
    }
}

/// Largest deviation of `b` from `a` over the row, in units of float precision: FLT_EPSILON of the
/// value (differences) or of max(|coordinate|, 1 texel) (points).
double deviation_in_float_steps(const std::vector<MappedPixel>& a, const std::vector<MappedPixel>& b) {
    double worst = 0;
    auto in_steps = [](double reference, double value, double scale) { return std::abs(value - reference) / (FLT_EPSILON * scale); };
    for (std::size_t i = 0; i < a.size(); ++i) {
        const double scale = std::max({std::abs(a[i].point.x), std::abs(a[i].point.y), 1.0});
        const reliefdf::ScreenDerivatives &da = a[i].differences, &db = b[i].differences;
        worst = std::max({worst, in_steps(a[i].point.x, b[i].point.x, scale), in_steps(a[i].point.y, b[i].point.y, scale),
                          in_steps(da.ux, db.ux, std::abs(da.ux) + 1e-3 * scale), in_steps(da.vx, db.vx, std::abs(da.vx) + 1e-3 * scale),
                          in_steps(da.uy, db.uy, std::abs(da.uy) + 1e-3 * scale), in_steps(da.vy, db.vy, std::abs(da.vy) + 1e-3 * scale)});
    }
    return worst;
}

}  // namespace

int main(int argc, char** argv) {
    int width = 1920, height = 1080, repeat = 9;
    double elevation_deg = 45, azimuth_deg = 30;
    CLI::App app{"Times perspective-correct texture coordinates and their forward differences over a frame",
                 "reliefdf_bench_texture_derivatives"};
    app.add_option("--width", width)->capture_default_str()->check(CLI::Range(2, 16384));
    app.add_option("--height", height)->capture_default_str()->check(CLI::Range(2, 16384));
    app.add_option("--elevation", elevation_deg, "Camera elevation above the top plane, degrees")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 90.0));
    app.add_option("--azimuth", azimuth_deg, "Camera azimuth around the z axis, degrees")->capture_default_str();
    app.add_option("--repeat", repeat, "Timed frames per method; the minimum is reported")->capture_default_str()->check(CLI::Range(1, 1000));
    CLI11_PARSE(app, argc, argv);

    // The tracer bench's view (TileCamera over a 256² tile, 60-degree field of view) at this frame size.
    const reliefdf::TileCamera camera(256, 256, reliefdf::radians(elevation_deg), reliefdf::radians(azimuth_deg));
    const RationalLinearMap map = camera.screen_to_top_plane(width, height);
    // Rows that see the sky have no texture coordinates; a frame that shows sky measures rows no
    // renderer would map.
    if (!(map.denominator(0.5, 0.5) > 0 && map.denominator(width - 0.5, 0.5) > 0)) {
        std::fprintf(stderr, "the top row sees the sky at elevation %g: raise --elevation\n", elevation_deg);
        return 2;
    }

    std::vector<MappedPixel> row_a(static_cast<std::size_t>(width)), row_b(row_a.size());
    double worst = 0;
    for (int j = 0; j < height; ++j) {
        direct_row(map, j, row_a);
        walked_row(map, j, row_b);
        worst = std::max(worst, deviation_in_float_steps(row_a, row_b));
    }
    if (!(worst <= 1)) {
        std::fprintf(stderr, "the walker differs from the direct form by %.3g float steps\n", worst);
        return 1;
    }

    double checksum = 0;
    auto timed_frame = [&](auto row_pass) {
        const auto t0 = std::chrono::steady_clock::now();
        for (int j = 0; j < height; ++j) {
            row_pass(map, j, row_a);
            const MappedPixel& p = row_a[static_cast<std::size_t>(j * 7 % width)];
            checksum += p.point.x + p.differences.vy;
        }
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    std::vector<double> direct_s, walker_s;
    timed_frame(direct_row), timed_frame(walked_row);  // warm-up
    for (int k = 0; k < repeat; ++k) {                 // alternating, so both see the same machine
        direct_s.push_back(timed_frame(direct_row));
        walker_s.push_back(timed_frame(walked_row));
    }
    const double direct_min = *std::min_element(direct_s.begin(), direct_s.end());
    const double walker_min = *std::min_element(walker_s.begin(), walker_s.end());
    const double pixels = double(width) * height;

    std::printf("# %dx%d frame, camera %g deg up, %g deg around, 60-degree field of view; %d frames per method, one thread\n",
                width, height, elevation_deg, azimuth_deg, repeat);
    std::printf("# walker vs direct: at most %.2g float steps apart; checksum %.17g\n", worst, checksum);
    std::printf("# median ms: direct %.2f, walker %.2f\n", reliefdf::bench::median(direct_s) * 1e3,
                reliefdf::bench::median(walker_s) * 1e3);
    std::printf("| frame | direct ms | walker ms | direct / walker | direct ns/pixel | walker ns/pixel | direct add/mul/div per pixel | walker add/mul/div per pixel |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    std::printf("| %dx%d | %.2f | %.2f | %.2f | %.2f | %.2f | 24 / 24 / 3 | 6 / 11 / 1 |\n", width, height, direct_min * 1e3,
                walker_min * 1e3, direct_min / walker_min, direct_min / pixels * 1e9, walker_min / pixels * 1e9);
    return 0;
}
