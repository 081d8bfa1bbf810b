/// @file pom_trace.cpp
/// @brief Parallax occlusion mapping (Tatarchuk 2006, DirectX SDK ParallaxOcclusionMapping) on the
/// triangulated height field; see pom_trace.h.
#include "reliefdf/runtime/pom_trace.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace reliefdf {

int pom_sample_count(double cos_theta, const PomOptions& options) {
    const double c = std::clamp(cos_theta, 0.0, 1.0);
    const double n = double(options.max_samples) + (double(options.min_samples) - double(options.max_samples)) * c;
    return std::max(1, int(std::lround(n)));
}

TraceHit pom_trace(const HeightField& field, double depth_texels, double x, double y, const Direction& d,
                   const PomOptions& options) {
    if (!(d.z > 0)) throw std::invalid_argument("pom_trace: the direction must point down (d.z > 0)");
    if (options.min_samples < 1 || options.max_samples < 1 || options.refine_steps < 0)
        throw std::invalid_argument("pom_trace: sample counts must be >= 1 and refine_steps >= 0");
    const double R = depth_texels;
    const int n = pom_sample_count(d.z, options);
    const double dt = R / n / d.z;  // ray length per depth step
    TraceHit h;
    // Gap = ray depth - surface depth at ray parameter t: >= 0 at or below the surface.
    auto gap = [&](double t) {
        ++h.fetches;
        return t * d.z - field.depth_at_texel(x + t * d.x, y + t * d.y);
    };
    auto finish = [&](double t) {
        h.t = t;
        h.x = x + t * d.x;
        h.y = y + t * d.y;
        h.z = t * d.z;
        return h;
    };

    // Linear search. lo: the last sample above the surface, with its gap (< 0).
    double lo = 0, g_lo = 0, g_hi = 0;
    int k = 0;
    for (; k < n; ++k) {
        const double t = k * dt;
        const double g = gap(t);
        ++h.steps;
        if (g >= 0) {
            g_hi = g;
            break;
        }
        lo = t;
        g_lo = g;
    }
    if (k == 0) {  // the entry point is on the surface (surface depth 0 there)
        h.converged = true;
        return finish(0);
    }
    // hi: the first sample at or below the surface; the floor (k == n) is solid and is not fetched.
    bool bracketed = k < n;
    double hi = bracketed ? k * dt : R / d.z;  // the floor exactly, not n * dt rounded

    for (int s = 0; s < options.refine_steps; ++s) {
        const double mid = 0.5 * (lo + hi);
        const double g = gap(mid);
        ++h.steps;
        if (g >= 0) {
            hi = mid;
            g_hi = g;
            bracketed = true;
        } else {
            lo = mid;
            g_lo = g;
        }
    }
    if (!bracketed) {  // every sample was above the surface: the ray goes to the floor
        h.converged = false;
        return finish(R / d.z);
    }
    h.converged = true;
    double t = 0.5 * (lo + hi);
    if (options.final_chord && g_hi - g_lo > 0) t = lo + (hi - lo) * (-g_lo) / (g_hi - g_lo);
    return finish(t);
}

}  // namespace reliefdf
