// The horizon-map bake (horizon_bake.h).
#include "reliefdf/bake/horizon_bake.h"

#include <tbb/parallel_for.h>

#include <atomic>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace reliefdf {
namespace {

/// The distances along a ray from a lattice point at which it crosses one family of parallel lattice
/// lines, k / rate for k = 1, 2, ... (none when the ray runs parallel to them).
class Crossings {
public:
    explicit Crossings(double rate) : step_(rate > 0 ? 1 / rate : std::numeric_limits<double>::infinity()), next_(step_) {}
    double next() const { return next_; }
    void advance() { next_ += step_; }

private:
    double step_, next_;
};

}  // namespace

double horizon_tangent(const HeightField& field, long i, long j, double phi, double min_tan) {
    const double cx = std::cos(phi), cy = std::sin(phi);
    const double d0 = field.sample(i, j), highest = field.min_depth();
    Crossings along_u(std::abs(cx)), along_v(std::abs(cy)), along_diagonal(std::abs(cx - cy));
    double best = 0;
    for (;;) {
        const double t = std::min({along_u.next(), along_v.next(), along_diagonal.next()});
        if (!std::isfinite(t) || (d0 - highest) <= std::max(best, min_tan) * t) break;
        const double rise = d0 - field.depth_at_lattice(double(i) + t * cx, double(j) + t * cy);
        best = std::max(best, rise / t);
        // Every family at this distance steps on (crossings of two families coincide at lattice points).
        if (along_u.next() == t) along_u.advance();
        if (along_v.next() == t) along_v.advance();
        if (along_diagonal.next() == t) along_diagonal.advance();
    }
    return best;
}

HorizonMap bake_horizon_map(const HeightField& field, const HorizonOptions& options) {
    if (auto problem = horizon_parameters_problem(options.sectors, radians(options.min_elevation_deg)))
        throw std::invalid_argument(*problem);
    const int w = field.width(), h = field.height(), s = options.sectors;
    const double min_tan = std::tan(radians(options.min_elevation_deg));
    std::vector<float> values(std::size_t(w) * std::size_t(h) * std::size_t(s));
    std::atomic<int> rows_done{0};
    tbb::parallel_for(0, h, [&](int j) {
        for (int i = 0; i < w; ++i)
            for (int k = 0; k < s; ++k) {
                // Rounded up to a float, so that the stored horizon is never below the exact one.
                const double exact = horizon_tangent(field, i, j, 2 * std::numbers::pi * k / s, min_tan);
                float stored = float(exact);
                if (double(stored) < exact) stored = std::nextafter(stored, std::numeric_limits<float>::infinity());
                values[(std::size_t(k) * std::size_t(h) + std::size_t(j)) * std::size_t(w) + std::size_t(i)] = stored;
            }
        if (options.progress) options.progress(++rows_done, h);
    });
    return HorizonMap(w, h, s, radians(options.min_elevation_deg), field.wrap(), std::move(values));
}

}  // namespace reliefdf
