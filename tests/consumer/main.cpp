// Writes a tiny volume, reads it back and sphere-traces it, through the installed (or added)
// reliefdf libraries only. Exit 0 when every step agrees with the analytic answer.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "reliefdf/runtime/sphere_trace.h"
#include "reliefdf/io/volume_io.h"
#include "reliefdf/runtime/volume_sampler.h"

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: consumer OUTPUT.vdb|OUTPUT.exr\n");
        return 2;
    }
    // A flat floor at depth R: the distance at depth z is R - z.
    reliefdf::Volume volume;
    volume.shape = {4, 4, 8, 2.0};
    volume.source = "analytic";
    reliefdf::Grid grid{"donnelly", {{"method", std::string("analytic")}}, {}};
    for (int k = 0; k < 8; ++k)
        for (int v = 0; v < 16; ++v) grid.values.push_back(float(2.0 - volume.shape.slice_depth(k)));
    volume.grids.push_back(grid);
    reliefdf::write_volume(volume, argv[1]);

    const reliefdf::Volume read = reliefdf::read_volume(argv[1]);
    const reliefdf::Grid* g = read.find("donnelly");
    if (g == nullptr || !(read.shape == volume.shape)) return 1;
    const reliefdf::VolumeSampler sample(read.shape, read.wrap, g->values.data());
    const double at = sample(1.3, 2.7, 0.9);
    // Straight down from the top: the steps close in on the plane at depth R (the last one lands on
    // it: below the last slice centre the clamped lookup no longer shrinks).
    const reliefdf::SphereTraceResult r = reliefdf::sphere_trace(sample, read.shape.depth_texels, 1.5, 1.5, {0, 0, 1});
    std::printf("sample %.6f, trace stopped at depth %.4f after %d steps\n", at, r.z, r.steps);
    return std::abs(at - 1.1) < 1e-6 && r.z <= 2.0 + 1e-9 && r.z > 1.8 && r.steps >= 2 ? 0 : 1;
}
