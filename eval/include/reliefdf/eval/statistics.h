#pragma once
/// @file statistics.h
/// @brief What a comparison measures of each method on the same rays: in converge mode the steps,
/// fetches, tunnelled rays, hit errors and error after k steps, with the breakdown of the steps by
/// height and angle; in fixed mode the error after exactly N steps and the rays already past the hit.
#include <algorithm>
#include <array>
#include <vector>

#include "reliefdf/eval/methods.h"
#include "reliefdf/eval/ray_result.h"
#include "reliefdf/eval/ray_set.h"
#include "reliefdf/runtime/height_field.h"

namespace reliefdf::eval {

/// The q-quantile of `sorted` (ascending): the element at floor(q n), the last one past the end.
template <class T>
T quantile(const std::vector<T>& sorted, double q) {
    return sorted[std::min(sorted.size() - 1, std::size_t(q * double(sorted.size())))];
}

/// What one method does with the rays in converge mode, summed up over them.
struct Stats {
    std::vector<int> steps;
    std::vector<int> fetches;
    long tunneled = 0;
    /// Rays whose exact walk gave up at the travel bound (TraceHit::bound): in steps and fetches (the
    /// work was done), not in the errors (they have no hit to measure).
    long bound = 0;
    double error_sum = 0, error_max = 0;  ///< over the rays that did not give up
    std::vector<double> error_after;      ///< mean |t - exact| after k fixed steps, k = 1..32
    bool breakdown = false;               ///< the two below are filled (the file's variants)
    std::array<double, kHeightBinEdges.size()> steps_at_height{};
    struct AngleBin {
        double rays = 0, steps = 0, fetches = 0;
    };
    std::array<AngleBin, kAngleBinEdges.size()> by_angle{};
};

/// Traces every ray with `method` and sums up; the rays in order, so that the sums do not depend
/// on the threads. A ray tunnels where the stepping stopped more than `epsilon` past its exact hit;
/// rays that give up at the travel bound are counted (Stats::bound) and left out of the errors;
/// `field` is the surface, for the breakdown by height of the file's variants.
Stats measure(const Method& method, const std::vector<SampleRay>& rays, double epsilon, const HeightField& field);

/// The numbers of one method in converge mode, per ray.
struct Summary {
    double mean_steps = 0;
    int p50_steps = 0, p90_steps = 0, p99_steps = 0, max_steps = 0;
    double mean_fetches = 0;
    long tunneled = 0;
    long bound = 0;  ///< rays that gave up at the travel bound (Stats::bound)
    /// |t - exact| over the rays that did not give up at the bound (NaN when all did); infinite for a
    /// ray the method lost otherwise (no hit).
    double mean_error = 0, max_error = 0;
    std::vector<double> error_after_steps;  ///< mean |t - exact| after k fixed steps, k = 1..32
    /// Mean steps per ray spent at sample points between `min` and `max` texels above the surface
    /// (the last bin's max is infinite).
    struct HeightBin {
        double min = 0, max = 0, mean_steps = 0;
    };
    /// The rays whose polar angle lies in [min_deg, max_deg), and their mean steps and fetches.
    struct AngleBin {
        double min_deg = 0, max_deg = 0, rays = 0, mean_steps = 0, mean_fetches = 0;
    };
    /// The breakdown (Stats::breakdown, the file's variants), one entry per bin; empty otherwise.
    std::vector<HeightBin> steps_by_height;
    std::vector<AngleBin> by_angle;
};

Summary summarize(const Stats& stats);

/// How far past the true hit a fixed-step point must be to count as past it, texels: above the
/// rounding of the exact hit's distance, below anything a renderer could show.
constexpr double kPastHitTolerance = 1e-6;

/// What one method does with the rays in --mode fixed.
struct FixedStats {
    std::vector<double> errors;  ///< |t - exact| per ray, after exactly N steps
    std::vector<int> fetches;
    long past_hit = 0;  ///< rays whose point lies more than kPastHitTolerance beyond the true hit
};

FixedStats measure_fixed(const Method& method, const std::vector<SampleRay>& rays, int steps);

/// The numbers of one method in fixed mode, per ray.
struct FixedSummary {
    double mean_error = 0, p50_error = 0, p99_error = 0, max_error = 0;
    long past_hit = 0;
    double past_hit_share = 0;
    double mean_fetches = 0;
};

FixedSummary summarize_fixed(FixedStats stats);

}  // namespace reliefdf::eval
