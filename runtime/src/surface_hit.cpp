#include "reliefdf/surface_hit.h"

#include <algorithm>
#include <cmath>
#include <limits>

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

}  // namespace

double first_surface_hit_lattice(const HeightField& field, double depth_texels, double x, double y, double z,
                                 const Direction& d, double t_max, int* cells) {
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
    double t0 = 0;
    while (t0 <= t_end) {
        const double t1 = std::min({wx.next, wy.next, t_end});
        ++visited;
        // The two triangles of the cell, split at the diagonal fx = fy.
        const long ci = wx.cell, cj = wy.cell;
        const double d00 = field.sample(ci, cj), d10 = field.sample(ci + 1, cj);
        const double d01 = field.sample(ci, cj + 1), d11 = field.sample(ci + 1, cj + 1);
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
        if (t1 >= t_end) break;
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
