#include "reliefdf/eval/statistics.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

#include "reliefdf/runtime/angles.h"

namespace reliefdf::eval {
namespace {

/// `field`: the surface, for the breakdown by height of the file's variants (whose k-step traces are
/// the first k steps of their converge-mode trace); null for the baselines.
RayResult trace_ray(const Method& method, const SampleRay& r, const HeightField* field) {
    RayResult result;
    result.hit = method.trace(r.x, r.y, r.d);
    if (!method.exact_finish) result.hit.stop_t = result.hit.t;
    std::array<double, kErrorCurveSteps> t_after;
    method.trace_steps(r.x, r.y, r.d, t_after);
    for (std::size_t k = 0; k < t_after.size(); ++k) result.error_after_k[k] = std::abs(t_after[k] - r.exact);
    if (field != nullptr)
        for (int k = 0; k < std::min(result.hit.steps, kErrorCurveSteps); ++k) {
            const double t = k == 0 ? 0.0 : t_after[std::size_t(k - 1)];  // where step k + 1 samples
            const double height = field->depth_at_texel(r.x + t * r.d.x, r.y + t * r.d.y) - t * r.d.z;
            std::size_t bin = 0;
            while (height >= kHeightBinEdges[bin] && bin + 1 < kHeightBinEdges.size()) ++bin;
            ++result.steps_at_height[bin];
        }
    return result;
}

}  // namespace

Stats measure(const Method& method, const std::vector<SampleRay>& rays, double epsilon, const HeightField& field) {
    std::vector<RayResult> results(rays.size());
    const HeightField* breakdown = method.exact_finish && !method.trace_all ? &field : nullptr;
    if (method.trace_all)
        method.trace_all(rays, results);
    else
        tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) { results[i] = trace_ray(method, rays[i], breakdown); });
    Stats s;
    s.error_after.assign(kErrorCurveSteps, 0.0);
    s.breakdown = breakdown != nullptr;
    for (std::size_t i = 0; i < rays.size(); ++i) {
        const TraceHit& h = results[i].hit;
        for (std::size_t b = 0; b < kHeightBinEdges.size(); ++b) s.steps_at_height[b] += results[i].steps_at_height[b];
        const double theta = degrees(polar_angle(rays[i].d));
        std::size_t a = 0;
        while (theta >= kAngleBinEdges[a] && a + 1 < kAngleBinEdges.size()) ++a;
        s.by_angle[a].rays += 1;
        s.by_angle[a].steps += h.steps;
        s.by_angle[a].fetches += h.fetches;
        s.steps.push_back(h.steps);
        s.fetches.push_back(h.fetches);
        s.tunneled += h.stop_t > rays[i].exact + epsilon;
        // The error curves are fixed-step traces, which the bound does not end: every ray counts.
        for (int k = 0; k < kErrorCurveSteps; ++k)
            s.error_after[std::size_t(k)] += results[i].error_after_k[std::size_t(k)] / double(rays.size());
        if (h.bound) {
            ++s.bound;  // no hit, so no hit error
            continue;
        }
        const double error = h.hit ? std::abs(h.t - rays[i].exact) : std::numeric_limits<double>::infinity();
        s.error_sum += error;
        s.error_max = std::max(s.error_max, error);
    }
    return s;
}

Summary summarize(const Stats& s) {
    std::vector<int> sorted = s.steps;
    std::sort(sorted.begin(), sorted.end());
    const auto pct = [&](double q) { return quantile(sorted, q); };
    const double rays = double(s.steps.size());
    double steps = 0, fetches = 0;
    for (int v : s.steps) steps += v;
    for (int v : s.fetches) fetches += v;
    Summary out;
    out.mean_steps = steps / rays;
    out.p50_steps = pct(0.5);
    out.p90_steps = pct(0.9);
    out.p99_steps = pct(0.99);
    out.max_steps = sorted.back();
    out.mean_fetches = fetches / rays;
    out.tunneled = s.tunneled;
    out.bound = s.bound;
    out.mean_error = rays > double(s.bound) ? s.error_sum / (rays - double(s.bound)) : std::numeric_limits<double>::quiet_NaN();
    out.max_error = s.error_max;
    out.error_after_steps = s.error_after;
    if (s.breakdown) {
        for (std::size_t b = 0; b < kHeightBinEdges.size(); ++b)
            out.steps_by_height.push_back({.min = b == 0 ? 0.0 : kHeightBinEdges[b - 1], .max = kHeightBinEdges[b], .mean_steps = s.steps_at_height[b] / rays});
        for (std::size_t a = 0; a < kAngleBinEdges.size(); ++a) {
            const Stats::AngleBin& bin = s.by_angle[a];
            out.by_angle.push_back({.min_deg = a == 0 ? 0.0 : kAngleBinEdges[a - 1], .max_deg = kAngleBinEdges[a], .rays = bin.rays, .mean_steps = bin.rays > 0 ? bin.steps / bin.rays : 0.0, .mean_fetches = bin.rays > 0 ? bin.fetches / bin.rays : 0.0});
        }
    }
    return out;
}

FixedStats measure_fixed(const Method& method, const std::vector<SampleRay>& rays, int steps) {
    std::vector<TraceHit> hits(rays.size());
    tbb::parallel_for(std::size_t(0), rays.size(),
                      [&](std::size_t i) { hits[i] = method.trace_fixed(rays[i].x, rays[i].y, rays[i].d, steps); });
    FixedStats s;
    for (std::size_t i = 0; i < rays.size(); ++i) {
        s.errors.push_back(std::abs(hits[i].t - rays[i].exact));
        s.fetches.push_back(hits[i].fetches);
        s.past_hit += hits[i].t > rays[i].exact + kPastHitTolerance;
    }
    return s;
}

FixedSummary summarize_fixed(FixedStats s) {
    std::sort(s.errors.begin(), s.errors.end());
    const auto pct = [&](double q) { return quantile(s.errors, q); };
    double error = 0, fetches = 0;
    for (double e : s.errors) error += e;
    for (int f : s.fetches) fetches += f;
    const double rays = double(s.errors.size());
    return {.mean_error = error / rays,
            .p50_error = pct(0.5),
            .p99_error = pct(0.99),
            .max_error = s.errors.back(),
            .past_hit = s.past_hit,
            .past_hit_share = double(s.past_hit) / rays,
            .mean_fetches = fetches / rays};
}

}  // namespace reliefdf::eval
