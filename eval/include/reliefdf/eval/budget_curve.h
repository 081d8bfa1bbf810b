#pragma once
/// @file budget_curve.h
/// @brief A method's fetch/error curve: its mean fetches and errors when it may take k steps before
/// its own finish, over a range of budgets k.
#include <array>
#include <vector>

#include "reliefdf/eval/methods.h"
#include "reliefdf/eval/ray_set.h"

namespace reliefdf::eval {

/// One point of a method's fetch/error curve: a budget of k steps (POM: linear samples; relaxed
/// cones: cone steps), then the method's own finish (ours: the exact cell walk; POM: its bisection;
/// relaxed cones: its binary search).
struct BudgetPoint {
    int k = 0;
    double mean_fetches = 0;
    double mean_error = 0;  ///< |t - t_exact|, texels, over the rays that did not give up at the travel bound
    double p99_error = 0;
};

/// The budgets of the curves.
constexpr std::array<int, 12> kBudgets = {1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64};

/// The method's mean fetches and mean and p99 error at each budget of kBudgets, with its own finish
/// (Method::trace_budget).
std::vector<BudgetPoint> budget_curve(const Method& method, const std::vector<SampleRay>& rays);

}  // namespace reliefdf::eval
