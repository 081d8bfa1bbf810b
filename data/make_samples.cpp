// Writes the sample height maps in data/ (16-bit PNG, tileable, 1 = top of the relief).
// Deterministic: the same files on every machine. Usage: reliefdf_make_samples OUTPUT_DIR [SIZE]
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

/// Integer hash -> [0,1), for lattice noise.
double hash01(std::uint32_t x, std::uint32_t y, std::uint32_t seed) {
    std::uint32_t h = x * 374761393u + y * 668265263u + seed * 2246822519u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return double((h ^ (h >> 16)) & 0xffffff) / double(0x1000000);
}

/// Periodic value noise on a `period`-cell lattice, smooth-interpolated.
double value_noise(double u, double v, int period, std::uint32_t seed) {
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
double bricks(double u, double v) {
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
double rocks(double u, double v) {
    double h = 0, amp = 0.5, total = 0;
    for (int octave = 0, period = 4; octave < 5; ++octave, period *= 2, amp *= 0.5) {
        h += amp * value_noise(u, v, period, 11 + octave);
        total += amp;
    }
    return std::clamp((h / total - 0.5) * 1.6 + 0.5, 0.0, 1.0);
}

/// Rounded studs on a grid: isolated bumps with steep flanks.
double studs(double u, double v) {
    const double n = 6;
    const double fx = u * n - std::floor(u * n) - 0.5, fy = v * n - std::floor(v * n) - 0.5;
    const double r = std::sqrt(fx * fx + fy * fy) / 0.35;
    return r < 1 ? 0.1 + 0.9 * std::sqrt(1 - r * r) : 0.1;
}

/// Wind ripples: smooth periodic waves of two wavelengths.
double dunes(double u, double v) {
    const double a = std::sin(2 * kPi * (3 * u + 1 * v)), b = std::sin(2 * kPi * (1 * u - 5 * v) + 1.3);
    return 0.5 + 0.3 * a + 0.15 * b;
}

bool write_map(const std::string& path, int size, const std::function<double(double, double)>& height) {
    std::vector<std::uint16_t> pixels(std::size_t(size) * size);
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
            const double h = std::clamp(height((i + 0.5) / size, (j + 0.5) / size), 0.0, 1.0);
            pixels[std::size_t(j) * size + i] = std::uint16_t(std::lround(h * 65535.0));
        }
    auto out = OIIO::ImageOutput::create(path);
    if (!out) return false;
    OIIO::ImageSpec spec(size, size, 1, OIIO::TypeDesc::UINT16);
    spec.attribute("oiio:ColorSpace", "Linear");  // heights are data, not colour
    return out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT16, pixels.data()) && out->close();
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || argc > 3) {
        std::fprintf(stderr, "usage: %s OUTPUT_DIR [SIZE]\n", argv[0]);
        return 2;
    }
    const std::string dir = argv[1];
    const int size = argc == 3 ? std::atoi(argv[2]) : 256;
    if (size < 1 || size > 16384) {
        std::fprintf(stderr, "error: SIZE must be in [1, 16384]\n");
        return 2;
    }
    const std::pair<const char*, double (*)(double, double)> maps[] = {
        {"bricks", bricks}, {"rocks", rocks}, {"studs", studs}, {"dunes", dunes}};
    for (const auto& [name, fn] : maps) {
        const std::string path = dir + "/" + name + ".png";
        if (!write_map(path, size, fn)) {
            std::fprintf(stderr, "error: cannot write %s: %s\n", path.c_str(), OIIO::geterror().c_str());
            return 1;
        }
    }
    return 0;
}
