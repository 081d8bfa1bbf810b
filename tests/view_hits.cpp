// view_hits MAP SCREENSHOT ELEV,AZIM,FOV DISTANCE WxH VARIANT: the view page's hits against the C++
// tracer's. SCREENSHOT is the page drawn with probe=hits (each hit's fractional texel position x in
// red, y in green, blue 255; anything else where no ray hits), its top-left W x H pixels the frame;
// the C++ side traces TileCamera's ray through every pixel's centre with ReliefTracer, as `reliefdf
// render` does. Prints the share of the pixels either side hits whose positions agree within 1e-2
// texel (both hit, fractional parts compared modulo 1; the 8-bit encoding adds up to 0.002), then the
// largest difference and the pixels only one side hits. Exit 0 when it could compare, 1 otherwise.
#include <OpenImageIO/imagebuf.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "reliefdf/io/volume_io.h"
#include "reliefdf/runtime/angles.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/tile_camera.h"

namespace {

/// a - b modulo 1, in [-0.5, 0.5].
double circular(double a, double b) {
    const double d = a - b;
    return d - std::round(d);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace reliefdf;
    if (argc != 7) {
        std::cerr << "usage: view_hits MAP SCREENSHOT ELEV,AZIM,FOV DISTANCE WxH VARIANT\n";
        return 1;
    }
    try {
        const Volume volume = read_volume(argv[1]);
        const HeightField field(volume.shape.width, volume.shape.height, volume.surface_depth, volume.wrap);
        const ReliefTracer tracer(volume, field);
        double elevation = 0, azimuth = 0, fov = 0;
        int w = 0, h = 0;
        if (std::sscanf(argv[3], "%lf,%lf,%lf", &elevation, &azimuth, &fov) != 3 || std::sscanf(argv[5], "%dx%d", &w, &h) != 2 ||
            w < 1 || h < 1)
            throw std::runtime_error("bad camera or size");
        const double distance = std::stod(argv[4]);
        TraceOptions options;
        options.variant = parse_trace_variant(argv[6]).value();

        OIIO::ImageBuf shot(argv[2]);
        if (!shot.read(0, 0, true, OIIO::TypeDesc::UINT8)) throw std::runtime_error(shot.geterror());
        if (shot.spec().width < w || shot.spec().height < h || shot.spec().nchannels < 3)
            throw std::runtime_error("the screenshot is smaller than the frame");
        std::vector<unsigned char> rgb(std::size_t(w) * std::size_t(h) * 3);
        if (!shot.get_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, 3), OIIO::TypeDesc::UINT8, rgb.data())) throw std::runtime_error(shot.geterror());

        const TileCamera camera(field.width(), field.height(), radians(elevation), radians(azimuth), radians(fov), distance);
        long hits = 0, within = 0, one_side = 0;
        double largest = 0;
        for (int py = 0; py < h; ++py)
            for (int px = 0; px < w; ++px) {
                const unsigned char* p = &rgb[(std::size_t(py) * std::size_t(w) + std::size_t(px)) * 3];
                const bool page_hit = p[2] == 255;
                std::optional<TraceHit> hit;
                if (const std::optional<ViewRay> ray = camera.ray_through(px + 0.5, py + 0.5, w, h)) {
                    const bool outside = volume.wrap == WrapMode::Clamp &&
                                         (ray->x < 0 || ray->y < 0 || ray->x > field.width() || ray->y > field.height());
                    if (!outside)
                        if (const TraceHit t = tracer.trace(ray->x, ray->y, ray->d, options); t.hit) hit = t;
                }
                if (!hit && !page_hit) continue;
                ++hits;
                if (!hit || !page_hit) {
                    ++one_side;
                    continue;
                }
                const double dx = circular(hit->x, p[0] / 255.0), dy = circular(hit->y, p[1] / 255.0);
                const double error = std::max(std::abs(dx), std::abs(dy));
                largest = std::max(largest, error);
                if (error <= 1e-2) ++within;
            }
        if (hits == 0) throw std::runtime_error("no pixel hits the relief");
        std::printf("%.6f\n%ld pixels hit, %ld within 1e-2 texel, largest difference %.4f texel, %ld hit on one side only\n",
                    double(within) / double(hits), hits, within, largest, one_side);
    } catch (const std::exception& e) {
        std::cerr << "view_hits: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
