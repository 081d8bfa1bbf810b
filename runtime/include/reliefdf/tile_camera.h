#pragma once
/// @file tile_camera.h
/// @brief A pinhole camera above a relief tile, looking at its centre: the view rays a renderer
/// sends through the tile, each starting where it enters the top plane (texel space, depth down).
/// `reliefdf compare --heatmap` and `reliefdf_bench_tracer --coherent` both use it.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "reliefdf/direction_bins.h"

namespace reliefdf {

struct ViewRay {
    double x = 0, y = 0;  ///< entry on the top plane, texels
    Direction d;          ///< unit, downward
};

class TileCamera {
public:
    /// A camera `distance_tiles` times the larger side away from the centre of a width x height
    /// tile, `elevation` above the top plane and `azimuth` around the z axis (radians), with full
    /// field of view `fov`.
    TileCamera(double width, double height, double elevation = std::numbers::pi / 4, double azimuth = std::numbers::pi / 6,
               double fov = std::numbers::pi / 3,
               double distance_tiles = 1.2) {
        const double cx = width / 2, cy = height / 2, distance = distance_tiles * std::max(width, height);
        eye_[0] = cx - distance * std::cos(elevation) * std::cos(azimuth);
        eye_[1] = cy - distance * std::cos(elevation) * std::sin(azimuth);
        eye_[2] = -distance * std::sin(elevation);  // above the top plane: negative depth
        double f[3] = {cx - eye_[0], cy - eye_[1], -eye_[2]};
        const double fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
        for (int k = 0; k < 3; ++k) fwd_[k] = f[k] / fl;
        const double rl = std::hypot(fwd_[0], fwd_[1]);
        right_[0] = -fwd_[1] / rl, right_[1] = fwd_[0] / rl, right_[2] = 0;
        up_[0] = fwd_[1] * right_[2] - fwd_[2] * right_[1];
        up_[1] = fwd_[2] * right_[0] - fwd_[0] * right_[2];
        up_[2] = fwd_[0] * right_[1] - fwd_[1] * right_[0];
        half_ = std::tan(fov / 2);
    }

    /// The ray through pixel (px, py) of a size x size image (row 0 at the top); nullopt when it
    /// does not go down into the relief.
    std::optional<ViewRay> ray(int px, int py, int size) const {
        const double sx = (2 * (px + 0.5) / size - 1) * half_, sy = (1 - 2 * (py + 0.5) / size) * half_;
        double d[3];
        for (int k = 0; k < 3; ++k) d[k] = fwd_[k] + sx * right_[k] + sy * up_[k];
        const double dl = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        ViewRay r;
        r.d = {d[0] / dl, d[1] / dl, d[2] / dl};
        if (!(r.d.z > 0)) return std::nullopt;
        const double t = -eye_[2] / r.d.z;  // to the top plane
        r.x = eye_[0] + t * r.d.x;
        r.y = eye_[1] + t * r.d.y;
        return r;
    }

private:
    double eye_[3], fwd_[3], right_[3], up_[3], half_;
};

}  // namespace reliefdf
