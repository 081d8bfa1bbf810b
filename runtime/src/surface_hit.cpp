#include "reliefdf/runtime/surface_hit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace reliefdf {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Parameter along the axis where the next cell boundary is crossed, and the step between them.
struct AxisWalk {
    long cell;
    int step;
    double next, delta;
    AxisWalk(double p, double dir) {
        cell = long(std::floor(p));
        if (dir > 0) {
            step = 1;
            next = (double(cell) + 1 - p) / dir;
            delta = 1 / dir;
        } else if (dir < 0) {
            step = -1;
            next = (p - double(cell)) / -dir;
            delta = -1 / dir;
        } else {
            step = 0;
            next = delta = kInf;
        }
    }
};

/// The four samples of lattice cell (ci, cj): one gather.
struct CellCorners {
    double d00, d10, d01, d11;
    CellCorners(const HeightField& field, long ci, long cj)
        : d00(field.sample(ci, cj)), d10(field.sample(ci + 1, cj)), d01(field.sample(ci, cj + 1)), d11(field.sample(ci + 1, cj + 1)) {}
    double least() const { return std::min({d00, d10, d01, d11}); }
};

/// The ray's first meeting with the two triangles of cell (ci, cj) over t in [t0, t1], or nullopt.
std::optional<double> intersect_cell(const CellCorners& c, long ci, long cj, double x, double y, double z,
                                     const Direction& d, double t0, double t1) {
    // The two triangles of the cell, split at the diagonal fx = fy.
    const double d00 = c.d00, d10 = c.d10, d01 = c.d01, d11 = c.d11;
    const double fx0 = x - double(ci), fy0 = y - double(cj);
    auto gap = [&](double t) {  // ray depth minus surface depth: >= 0 at or below the surface
        return z + t * d.z - cell_depth(d00, d10, d01, d11, fx0 + t * d.x, fy0 + t * d.y);
    };
    // fx - fy = (fx0 - fy0) + t (dx - dy) changes sign at most once: split the piece there.
    double pieces[3] = {t0, t1, t1};
    int n = 2;
    const double slope = d.x - d.y;
    if (slope != 0) {
        const double t_diag = -(fx0 - fy0) / slope;
        if (t_diag > t0 && t_diag < t1) {
            pieces[1] = t_diag;
            pieces[2] = t1;
            n = 3;
        }
    }
    for (int p = 0; p + 1 < n; ++p) {
        const double ta = pieces[p], tb = pieces[p + 1];
        // Linear on a piece (one triangle), so the first root is found by interpolation.
        const double ga = gap(ta), gb = gap(tb);
        if (ga >= 0) return ta;
        if (gb >= 0) return std::min(tb, ta + (tb - ta) * (-ga) / (gb - ga));
    }
    return std::nullopt;
}

/// Whether the ray stays shallower than `least_depth` over [t0, t1], with a margin for the rounding of
/// cell_depth (which the cell test compares against).
bool stays_above(double z, double dz, double t0, double t1, double least_depth) {
    const double deepest = dz >= 0 ? z + t1 * dz : z + t0 * dz;
    return deepest < least_depth - 1e-9 * (1 + std::abs(least_depth));
}

}  // namespace

double first_surface_hit_lattice(const HeightField& field, double depth_texels, double x, double y, double z,
                                 const Direction& d, double t_max, int* cells, const HeightPyramid* pyramid) {
    int visited = 0;
    struct Report {  // sets *cells on every return
        int* out;
        const int& n;
        ~Report() {
            if (out) *out = n;
        }
    } report{cells, visited};
    if (z >= depth_texels || z >= field.depth_at_lattice(x, y)) return 0.0;
    // The floor, or the top plane for rays going up (visibility queries).
    const double t_floor = d.z > 0 ? (depth_texels - z) / d.z : kInf;
    const double t_top = d.z < 0 ? z / -d.z : kInf;
    // A level ray has neither: without a caller's limit, stop after crossing the tile a few times
    // (with repeat the pattern recurs; with clamp the border extends flat forever).
    const double t_level = d.z == 0 ? 4.0 * double(field.width() + field.height()) : kInf;
    const double t_end = std::min({t_max, t_floor, t_top, t_level});
    AxisWalk wx(x, d.x), wy(y, d.y);
    const bool repeat = field.wrap() == WrapMode::Repeat;
    const int top_level = pyramid != nullptr ? pyramid->levels() - 1 : -1;
    // Blocks are tried after every cell the ray crossed above its highest corner:
    // a ray that met a cell's corners closely is near the surface, where block tests only add fetches.
    bool may_ascend = false;
    int level = 0;  // the level of the last block skipped
    double t0 = 0;
    while (t0 <= t_end) {
        // Skip the largest block around the current cell that the ray crosses above its highest point.
        const long ci = wx.cell, cj = wy.cell;
        const long wi = repeat ? field.wrap_x(ci) : ci, wj = repeat ? field.wrap_y(cj) : cj;
        bool skipped = false;
        if (may_ascend && wi >= 0 && wj >= 0 && wi < pyramid->cells_x() && wj < pyramid->cells_y()) {
            for (int l = std::min(level + 1, top_level); l > 0 && !skipped; --l) {
                ++visited;  // one texel of the pyramid
                const int bi = int(wi >> l), bj = int(wj >> l);
                const double x_lo = double(ci - wi + (long(bi) << l));
                const double x_hi = double(ci - wi + std::min(long(bi + 1) << l, long(pyramid->cells_x())));
                const double y_lo = double(cj - wj + (long(bj) << l));
                const double y_hi = double(cj - wj + std::min(long(bj + 1) << l, long(pyramid->cells_y())));
                const double tx = d.x > 0 ? (x_hi - x) / d.x : d.x < 0 ? (x - x_lo) / -d.x
                                                                       : kInf;
                const double ty = d.y > 0 ? (y_hi - y) / d.y : d.y < 0 ? (y - y_lo) / -d.y
                                                                       : kInf;
                const double t_exit = std::min({tx, ty, t_end});
                // A block the ray only touches at t0 (rounding at its boundary) is left to the cells.
                if (!(t_exit > t0) || !stays_above(z, d.z, t0, t_exit, pyramid->min_depth(l, bi, bj))) continue;
                skipped = true;
                level = l;
                if (t_exit >= t_end) {
                    t0 = t_end;
                    break;
                }
                // On to the cell the ray enters at t_exit, by the walk's own increments.
                while (wx.next <= t_exit && wx.step != 0) wx.cell += wx.step, wx.next += wx.delta;
                while (wy.next <= t_exit && wy.step != 0) wy.cell += wy.step, wy.next += wy.delta;
                t0 = t_exit;
            }
            if (skipped) {
                if (t0 >= t_end) break;
                continue;
            }
        }
        level = 0;
        const double t1 = std::min({wx.next, wy.next, t_end});
        ++visited;
        const CellCorners corners(field, ci, cj);
        if (const std::optional<double> hit = intersect_cell(corners, ci, cj, x, y, z, d, t0, t1)) return *hit;
        if (t1 >= t_end) break;
        if (top_level > 0) may_ascend = stays_above(z, d.z, t0, t1, corners.least());
        if (wx.next <= wy.next) {
            wx.cell += wx.step;
            wx.next += wx.delta;
        } else {
            wy.cell += wy.step;
            wy.next += wy.delta;
        }
        t0 = t1;
    }
    return t_end == t_floor && t_floor <= t_max ? t_floor : kInf;
}

}  // namespace reliefdf
