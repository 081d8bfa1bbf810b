// The reference the Python tests hold Tracer.trace to: ReliefTracer::trace_batch over all rays in
// one serial call, on the volume as read from its file (independent of the bindings' chunking and
// threads).
//
// Usage: trace_batch_reference VOLUME RAYS HITS VARIANT MODE EPSILON
//   RAYS: N x 5 float64 (x, y, dx, dy, dz), native byte order, as numpy's tofile writes them.
//   HITS: written as N x 8 float64 (hit, t, x, y, z, steps, fetches, converged).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/io/volume_io.h"

int main(int argc, char** argv) {
    using namespace reliefdf;
    if (argc != 7) {
        std::cerr << "usage: trace_batch_reference VOLUME RAYS HITS VARIANT MODE EPSILON\n";
        return 2;
    }
    try {
        const Volume volume = read_volume(argv[1]);
        const HeightField field(volume.shape.width, volume.shape.height, volume.surface_depth, volume.wrap);
        const ReliefTracer tracer(volume, field);
        TraceOptions options;
        options.variant = parse_trace_variant(argv[4]).value();
        options.mode = std::string(argv[5]) == "fixed" ? TraceMode::FixedSteps : TraceMode::Converge;
        options.epsilon = std::strtod(argv[6], nullptr);

        std::ifstream in(argv[2], std::ios::binary);
        std::vector<double> rays;
        for (double v; in.read(reinterpret_cast<char*>(&v), sizeof v);) rays.push_back(v);
        const std::size_t n = rays.size() / 5;
        std::vector<std::pair<double, double>> entries(n);
        std::vector<Direction> directions(n);
        for (std::size_t i = 0; i < n; ++i) {
            entries[i] = {rays[5 * i], rays[5 * i + 1]};
            directions[i] = {rays[5 * i + 2], rays[5 * i + 3], rays[5 * i + 4]};
        }
        std::vector<TraceHit> hits(n);
        tracer.trace_batch(entries, directions, options, hits);

        std::ofstream out(argv[3], std::ios::binary);
        for (const TraceHit& h : hits) {
            const double row[8] = {double(h.hit), h.t, h.x, h.y, h.z, double(h.steps), double(h.fetches), double(h.converged)};
            out.write(reinterpret_cast<const char*>(row), sizeof row);
        }
        return out ? 0 : 1;
    } catch (const std::exception& e) {
        std::cerr << "trace_batch_reference: " << e.what() << "\n";
        return 1;
    }
}
