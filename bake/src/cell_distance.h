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

/// The two triangles of a lattice cell, split on the (0,0)-(1,1) diagonal:
/// T0 = {0 <= y <= x <= 1} with corners 00, 10, 11 and T1 = {0 <= x <= y <= 1} with 00, 11, 01.
enum class CellTriangle { T0,
                          T1 };

/// Squared distance from P = (px, py, z), in the cell's frame (corner 00 at the origin), to the solid
/// below one triangle of the cell with corner depths d00, d10, d01, d11.
inline double triangle_squared_distance(CellTriangle tri, double px, double py, double z, double d00, double d10,
                                        double d01, double d11) {
    using detail::edge_squared_distance;
    const bool t0 = tri == CellTriangle::T0;
    // Plane d = d00 + x gx + y gy, and the corner that is not on the diagonal.
    const double gx = t0 ? d10 - d00 : d11 - d01, gy = t0 ? d11 - d10 : d01 - d00;
    auto inside = [t0](double x, double y) { return t0 ? (0 <= y && y <= x && x <= 1) : (0 <= x && x <= y && y <= 1); };
    const double h = d00 + px * gx + py * gy - z;  // height of P above the plane, vertically
    if (h <= 0) {
        if (inside(px, py)) return 0.0;
    } else {
        const double s = h / (1 + gx * gx + gy * gy);  // the perpendicular foot is P - s (gx, gy)
        if (inside(px - gx * s, py - gy * s)) return h * s;
    }
    // Otherwise the minimum of this convex problem lies on the triangle's boundary.
    const double dc = t0 ? d10 : d01, cx = t0 ? 1 : 0, cy = t0 ? 0 : 1;
    return std::min({edge_squared_distance(px, py, d00 - z, 1, 1, d11 - d00),                      // diagonal
                     edge_squared_distance(px, py, d00 - z, cx, cy, dc - d00),                     // 00 -> corner
                     edge_squared_distance(px - cx, py - cy, dc - z, 1 - cx, 1 - cy, d11 - dc)});  // corner -> 11
}

/// Both triangles: the exact squared distance to the solid over the whole cell.
inline double cell_squared_distance(double px, double py, double z, double d00, double d10, double d01, double d11) {
    return std::min(triangle_squared_distance(CellTriangle::T0, px, py, z, d00, d10, d01, d11),
                    triangle_squared_distance(CellTriangle::T1, px, py, z, d00, d10, d01, d11));
}

}  // namespace reliefdf
