#include <array>
#include <cstdint>
#include <limits>

#include "ray_lanes.h"

namespace reliefdf::detail {

void step_rays_interleaved(LaneRay* rays, std::size_t count, const LaneOptions& options) {
    // Twelve rays in turn: enough independent fetches in flight to cover a miss to the last-level
    // cache, few enough that their state stays in L1.
    constexpr std::size_t kLanes = 12;
    std::array<std::size_t, kLanes> lane{};
    std::size_t active = 0, next = 0;
    while (active < kLanes && next < count) lane[active++] = next++;
    while (active > 0) {
        for (std::size_t l = 0; l < active;) {
            if (step_ray(rays[lane[l]], options)) {
                ++l;
            } else if (next < count) {
                lane[l++] = next++;
            } else {
                lane[l] = lane[--active];
            }
        }
    }
}

#if defined(RELIEFDF_AVX2_LANES)
bool avx2_lanes_available(const VolumeShape& shape) {
    return __builtin_cpu_supports("avx2") && shape.voxel_count() < std::size_t(std::numeric_limits<std::int32_t>::max());
}
#else  // no AVX2 kernel in this build
bool avx2_lanes_available(const VolumeShape&) { return false; }
void step_rays_avx2(LaneRay* rays, std::size_t count, const LaneOptions& options) { step_rays_interleaved(rays, count, options); }
#endif

}  // namespace reliefdf::detail
