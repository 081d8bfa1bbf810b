#include "reliefdf/eval/heatmap.h"

#include <tbb/parallel_for.h>

#include <optional>

#include "reliefdf/runtime/tile_camera.h"

namespace reliefdf::eval {

std::vector<int> heatmap_fetches(const Trace& trace, const VolumeShape& shape) {
    constexpr int kSize = kHeatmapSize;
    const TileCamera camera(shape.width, shape.height);
    std::vector<int> steps(std::size_t(kSize) * kSize, -1);
    tbb::parallel_for(0, kSize, [&](int py) {
        for (int px = 0; px < kSize; ++px) {
            const std::optional<ViewRay> r = camera.ray(px, py, kSize);
            if (!r || r->x < 0 || r->y < 0 || r->x > shape.width || r->y > shape.height) continue;
            steps[std::size_t(py) * kSize + px] = trace(r->x, r->y, r->d).fetches;
        }
    });
    return steps;
}

}  // namespace reliefdf::eval
