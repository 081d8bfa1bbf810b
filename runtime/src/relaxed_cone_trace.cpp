/// @file relaxed_cone_trace.cpp
/// @brief Relaxed cone stepping (Policarpo & Oliveira, GPU Gems 3 ch. 18) on the triangulated height
/// field; see relaxed_cone_trace.h.
#include "reliefdf/runtime/relaxed_cone_trace.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace reliefdf {

RelaxedConeTracer::RelaxedConeTracer(const HeightField& field, const std::vector<float>& cone_ratios)
    : field_(field), ratios_(cone_ratios) {
    if (cone_ratios.size() != std::size_t(field.width()) * std::size_t(field.height()))
        throw std::invalid_argument("RelaxedConeTracer: the cone map does not have width*height ratios");
    for (float r : cone_ratios)
        if (!(r >= 0) || !std::isfinite(r)) throw std::invalid_argument("RelaxedConeTracer: cone ratios must be finite and >= 0");
}

double RelaxedConeTracer::cone_ratio(double x, double y, ConeLookup lookup) const {
    const double u = texel_to_lattice(x), v = texel_to_lattice(y);
    // Nearest: the sample whose texel holds (x, y). Rounded from u, v as the lookup always was
    // (floor(u + 0.5), which is not always floor(x) in floating point), so results stay identical.
    if (lookup == ConeLookup::Nearest) return ratio_at(long(std::floor(lattice_to_texel(u))), long(std::floor(lattice_to_texel(v))));
    const double fu = std::floor(u), fv = std::floor(v);
    const long i = long(fu), j = long(fv);
    const double ax = u - fu, ay = v - fv;
    const double r0 = ratio_at(i, j) + ax * (double(ratio_at(i + 1, j)) - ratio_at(i, j));
    const double r1 = ratio_at(i, j + 1) + ax * (double(ratio_at(i + 1, j + 1)) - ratio_at(i, j + 1));
    return r0 + ay * (r1 - r0);
}

TraceHit RelaxedConeTracer::trace(double x, double y, const Direction& d, const RelaxedConeTraceOptions& options) const {
    if (!(d.z > 0)) throw std::invalid_argument("RelaxedConeTracer: the direction must point down (d.z > 0)");
    if (options.cone_steps < 0 || options.binary_steps < 0)
        throw std::invalid_argument("RelaxedConeTracer: step counts must be >= 0");
    const double rho = std::hypot(d.x, d.y) / d.z;  // horizontal texels per texel of depth
    TraceHit h;
    bool bracketed = false;
    // Ray depth minus surface depth at ray parameter t: >= 0 at or below the surface.
    auto gap = [&](double t) {
        ++h.fetches;
        return t * d.z - field_.depth_at_texel(x + t * d.x, y + t * d.y);
    };

    double t = 0, t_prev = 0;  // t_prev: where the last cone step that moved started
    for (int s = 0; s < options.cone_steps; ++s) {
        const double px = x + t * d.x, py = y + t * d.y;
        const double c = cone_ratio(px, py, options.lookup);
        ++h.fetches;
        ++h.steps;
        const double height = -gap(t);
        if (!(height > 0)) {  // at or below the surface: no later step would move
            bracketed = true;
            break;
        }
        // Depth advance to the boundary of the cone under (px, py). A vertical ray goes straight to
        // the surface (the column above a surface point is free), whatever the cone.
        const double dz = rho + c > 0 ? c * height / (rho + c) : height;
        t_prev = t;
        t += dz / d.z;
    }

    double t_hit = t;
    if (options.binary_steps > 0) {
        const double a = options.search == ConeSearchRange::WholeRay ? 0.0 : t_prev;
        double half = 0.5 * (t - a);
        double p = a + half;
        for (int s = 0; s < options.binary_steps; ++s) {
            const double g = gap(p);
            ++h.steps;
            half *= 0.5;
            if (g < 0) {
                p += half;  // above the surface: the crossing is ahead
            } else {
                p -= half;
                bracketed = true;
            }
        }
        t_hit = p;
    }
    h.converged = bracketed;
    h.t = t_hit;
    h.x = x + t_hit * d.x;
    h.y = y + t_hit * d.y;
    h.z = t_hit * d.z;
    return h;
}

}  // namespace reliefdf
