#include "reliefdf/eval/budget_curve.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "reliefdf/eval/statistics.h"

namespace reliefdf::eval {

std::vector<BudgetPoint> budget_curve(const Method& method, const std::vector<SampleRay>& rays) {
    std::vector<BudgetPoint> curve;
    std::vector<double> errors(rays.size());
    std::vector<int> fetches(rays.size());
    for (const int k : kBudgets) {
        tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) {
            const TraceHit h = method.trace_budget(rays[i].x, rays[i].y, rays[i].d, k);
            errors[i] = std::abs(h.t - rays[i].exact);
            fetches[i] = h.fetches;
        });
        BudgetPoint p{.k = k};
        for (std::size_t i = 0; i < rays.size(); ++i) {
            p.mean_fetches += fetches[i];
            p.mean_error += errors[i];
        }
        p.mean_fetches /= double(rays.size());
        p.mean_error /= double(rays.size());
        std::sort(errors.begin(), errors.end());
        p.p99_error = quantile(errors, 0.99);
        curve.push_back(p);
    }
    return curve;
}

}  // namespace reliefdf::eval
