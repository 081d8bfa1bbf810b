#include "reliefdf/eval/budget_curve.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "reliefdf/eval/statistics.h"

namespace reliefdf::eval {

std::vector<BudgetPoint> budget_curve(const Method& method, const std::vector<SampleRay>& rays) {
    std::vector<BudgetPoint> curve;
    std::vector<double> errors(rays.size());
    std::vector<int> fetches(rays.size());
    for (const int k : kBudgets) {
        tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) {
            const TraceHit h = method.trace_budget(rays[i].x, rays[i].y, rays[i].d, k);
            // A ray that gave up at the travel bound has no hit to measure (as in Stats): NaN, left out.
            errors[i] = h.bound ? std::numeric_limits<double>::quiet_NaN() : std::abs(h.t - rays[i].exact);
            fetches[i] = h.fetches;
        });
        BudgetPoint p{.k = k};
        std::vector<double> measured;
        measured.reserve(rays.size());
        for (std::size_t i = 0; i < rays.size(); ++i) {
            p.mean_fetches += fetches[i];
            if (std::isnan(errors[i])) continue;
            p.mean_error += errors[i];
            measured.push_back(errors[i]);
        }
        p.mean_fetches /= double(rays.size());
        if (measured.empty()) {
            p.mean_error = p.p99_error = std::numeric_limits<double>::quiet_NaN();
        } else {
            p.mean_error /= double(measured.size());
            std::sort(measured.begin(), measured.end());
            p.p99_error = quantile(measured, 0.99);
        }
        curve.push_back(p);
    }
    return curve;
}

}  // namespace reliefdf::eval
