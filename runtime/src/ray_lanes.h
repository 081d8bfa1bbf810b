#pragma once
/// @file ray_lanes.h
/// @brief (internal) The sphere-tracing loop of ReliefTracer for a batch of rays. Each step is one
/// dependent fetch (trilinear or nearest, as the ray's grid is read), usually a cache miss, so a
/// single ray keeps the core waiting on memory; stepping many rays side by side gives it independent
/// fetches to overlap, and with AVX2 four rays share each instruction (gathers for the eight
/// corners of trilinear grids). Every kernel takes exactly the
/// steps step_ray() takes, in the same double arithmetic, so the results are identical.
#include <cstddef>

#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/volume_sampler.h"

namespace reliefdf::detail {

/// One ray in flight. Rays without a grid are not stepped; those with one must be finite, go down
/// and enter within 2^40 texels (ReliefTracer admits only such rays).
struct LaneRay {
    double x = 0, y = 0;  ///< entry point on the top plane, texels
    Direction d;
    const VolumeSampler* grid = nullptr;
    double offset = 0;   ///< subtracted from every sample (m for the Donnelly map)
    double stop = 0.05;  ///< converge mode: the stepping ends once the sampled value is at most this
    double t = 0;        ///< distance travelled
    int steps = 0;
};

struct LaneOptions {
    double depth_texels = 1;
    int limit = 64;        ///< steps at most
    bool converge = true;  ///< stop once the sampled value is <= the ray's `stop`
};

/// One step: false once the ray is done (step cap, floor, or converged). The reference semantics.
inline bool step_ray(LaneRay& r, const LaneOptions& o) {
    if (r.grid == nullptr || r.steps >= o.limit) return false;
    const double z = r.t * r.d.z;
    if (z >= o.depth_texels) return false;
    const double value = double((*r.grid)(r.x + r.t * r.d.x, r.y + r.t * r.d.y, z)) - r.offset;
    ++r.steps;
    if (o.converge && value <= r.stop) return false;
    if (value > 0) r.t += value;
    return true;
}

/// Steps every ray until it is done, several at a time (portable scalar code).
void step_rays_interleaved(LaneRay* rays, std::size_t count, const LaneOptions& options);

/// Whether step_rays_avx2 can run here: an x86-64 build, a CPU with AVX2, and a volume of fewer
/// than INT32_MAX (2^31 - 1) voxels (32-bit gather indices). trace_batch also needs every ray of a
/// chunk on a trilinear grid.
bool avx2_lanes_available(const VolumeShape& shape);
/// The same as step_rays_interleaved, four rays per AVX2 vector. All grids must share one shape
/// and wrap mode, and be read by trilinear lookups.
void step_rays_avx2(LaneRay* rays, std::size_t count, const LaneOptions& options);

}  // namespace reliefdf::detail
