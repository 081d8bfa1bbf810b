#pragma once
/// @file cell_distance.h
/// @brief Exact squared distance from a point to the part of the relief solid over one lattice cell
/// (two triangles split on the (0,0)-(1,1) diagonal): min over q in the cell of
/// |p - q|^2 + max(0, d(q) - z)^2. Convex on each triangle, so its minimum is the perpendicular foot
/// when that lies over the triangle, else the minimum over the triangle's edges.

#include <algorithm>
#include <cmath>
#include <limits>

namespace reliefdf {
namespace detail {

/// min over t in [0,1] of |w - tE|^2 + max(0, h + t de)^2, with w = P - A and h = d(A) - z:
/// piecewise quadratic and convex, so the minimum of each piece clamped to its interval.
inline double edge_squared_distance(double wx, double wy, double h, double ex, double ey, double de) {
    const double ee = ex * ex + ey * ey, we = wx * ex + wy * ey;
    auto f = [&](double t) {
        const double dx = wx - t * ex, dy = wy - t * ey, v = std::max(0.0, h + t * de);
        return dx * dx + dy * dy + v * v;
    };
    // Split [0,1] where the edge crosses depth z: "active" where the surface lies deeper than P.
    double active_lo = 0, active_hi = 1, free_lo = 0, free_hi = 1;
    if (de == 0) {
        (h > 0 ? free_lo : active_lo) = 2;  // empty interval
    } else {
        const double t0 = -h / de;
        if (de > 0) {
            free_hi = std::min(t0, 1.0);
            active_lo = std::max(t0, 0.0);
        } else {
            active_hi = std::min(t0, 1.0);
            free_lo = std::max(t0, 0.0);
        }
    }
    double best = std::min(f(0.0), f(1.0));
    if (free_lo <= free_hi) best = std::min(best, f(std::clamp(we / ee, free_lo, free_hi)));
    if (active_lo <= active_hi) best = std::min(best, f(std::clamp((we - h * de) / (ee + de * de), active_lo, active_hi)));
    return best;
}

}  // namespace detail

/// P = (px, py, z) in the cell's frame (corner 00 at the origin, unit cell); d00..d11 corner depths.
inline double cell_squared_distance(double px, double py, double z, double d00, double d10, double d01, double d11) {
    using detail::edge_squared_distance;
    // T0 = {0 <= y <= x <= 1}: d = d00 + x (d10 - d00) + y (d11 - d10).
    // T1 = {0 <= x <= y <= 1}: d = d00 + x (d11 - d01) + y (d01 - d00).
    const double g0x = d10 - d00, g0y = d11 - d10, g1x = d11 - d01, g1y = d01 - d00;
    const double h0 = d00 + px * g0x + py * g0y - z, h1 = d00 + px * g1x + py * g1y - z;
    auto in_t0 = [](double x, double y) { return 0 <= y && y <= x && x <= 1; };
    auto in_t1 = [](double x, double y) { return 0 <= x && x <= y && y <= 1; };
    double best = std::numeric_limits<double>::infinity();
    if ((h0 <= 0 && in_t0(px, py)) || (h1 <= 0 && in_t1(px, py))) return 0.0;
    if (h0 > 0) {  // perpendicular foot on T0's plane
        const double s = h0 / (1 + g0x * g0x + g0y * g0y);
        if (in_t0(px - g0x * s, py - g0y * s)) best = h0 * s;
    }
    if (h1 > 0) {
        const double s = h1 / (1 + g1x * g1x + g1y * g1y);
        if (in_t1(px - g1x * s, py - g1y * s)) best = std::min(best, h1 * s);
    }
    // The five edges: four sides and the diagonal; together the boundaries of both triangles.
    const double h00 = d00 - z, h11 = d11 - z;
    return std::min({best,
                     edge_squared_distance(px, py, h00, 1, 0, d10 - d00),            // 00 -> 10
                     edge_squared_distance(px, py, h00, 0, 1, d01 - d00),            // 00 -> 01
                     edge_squared_distance(px, py, h00, 1, 1, d11 - d00),            // 00 -> 11
                     edge_squared_distance(px - 1, py - 1, h11, -1, 0, d01 - d11),   // 11 -> 01
                     edge_squared_distance(px - 1, py - 1, h11, 0, -1, d10 - d11)});  // 11 -> 10
}

}  // namespace reliefdf
