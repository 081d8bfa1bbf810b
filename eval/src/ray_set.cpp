#include "reliefdf/eval/ray_set.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <random>

#include "reliefdf/reference/exact_ray.h"
#include "reliefdf/runtime/angles.h"
#include "reliefdf/runtime/ray.h"

namespace reliefdf::eval {

std::vector<SampleRay> draw_rays(const Scene& scene, const RaySetOptions& options) {
    const VolumeShape& shape = scene.volume.shape;
    const double max_angle = radians(options.max_angle_deg);
    const ExactRayCaster exact(scene.field, shape.depth_texels * std::tan(max_angle) + 2);
    std::vector<SampleRay> rays(std::size_t(options.rays));
    std::mt19937_64 rng(options.seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (SampleRay& r : rays) {
        r.d = sample_cone_direction(max_angle, rng);
        r.x = u(rng) * shape.width;
        r.y = u(rng) * shape.height;
    }
    tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) {
        rays[i].exact = exact.first_hit(reliefdf::Ray::entering(rays[i].x, rays[i].y, rays[i].d));
    });
    return rays;
}

}  // namespace reliefdf::eval
