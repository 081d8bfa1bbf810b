#pragma once
/// @file sphere_trace.h
/// @brief Sphere tracing (J. C. Hart, "Sphere tracing", The Visual Computer 12, 1996) of a view ray
/// through one baked grid, as Donnelly's shader does (GPU Gems 2, ch. 8): step along the ray by the
/// trilinearly sampled distance until it falls below a stop distance. The exact final approach to
/// the surface is the caller's (ReliefTracer finishes exactly against the height samples).
#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/volume_sampler.h"

namespace reliefdf {

struct SphereTraceOptions {
    /// Stop once the (offset) sampled value is at most this, texels.
    double stop_distance = 0.05;
    int max_steps = 256;
    /// Subtracted from every sample: half the voxel diagonal makes an exact Donnelly map safe under
    /// trilinear lookups (docs/algorithms.md "What is stored, and why trilinear lookups of it are safe"); the
    /// refined and cone maps need 0.
    double value_offset = 0;
};

struct SphereTraceResult {
    double x = 0, y = 0, z = 0;  ///< where it stopped, texel space
    double t = 0;                ///< distance travelled along the ray
    int steps = 0;               ///< grid fetches
    bool stopped = false;        ///< reached the stop distance (not the step cap or the floor)
};

/// Traces from (x, y) on the top plane (texel space) along the downward unit direction d.
inline SphereTraceResult sphere_trace(const VolumeSampler& grid, double depth_texels, double x, double y,
                                      const Direction& d, const SphereTraceOptions& options = {}) {
    SphereTraceResult r;
    for (r.steps = 0; r.steps < options.max_steps;) {
        r.x = x + r.t * d.x;
        r.y = y + r.t * d.y;
        r.z = r.t * d.z;
        if (r.z >= depth_texels) return r;  // the floor
        const double value = grid(r.x, r.y, r.z) - options.value_offset;
        ++r.steps;
        if (value <= options.stop_distance) {
            r.stopped = true;
            return r;
        }
        r.t += value;
    }
    r.x = x + r.t * d.x;
    r.y = y + r.t * d.y;
    r.z = r.t * d.z;
    return r;
}

}  // namespace reliefdf
