#pragma once
// `reliefdf compare --plot`: the figure of a comparison, drawn with OpenImageIO's line and text
// primitives (no plotting library is among the dependencies).
#include <string>
#include <vector>

#include "reliefdf/eval/budget_curve.h"

namespace reliefdf::cli {

using eval::BudgetPoint;

/// What the plot shows of one method.
struct PlotSeries {
    std::string name;
    std::vector<double> error_after_k;  ///< mean |t - t_exact| after k = 1, 2, ... fixed steps, no finish
    std::vector<int> converge_steps;    ///< steps of every ray in converge mode
    std::vector<BudgetPoint> budget;    ///< in increasing k
};

/// Writes a 2 x 2 panel PNG, one colour per method, with titles, ticks and a legend:
/// - top left: mean error after k fixed steps without any finish (log);
/// - top right: the share of rays by step count in converge mode (steps up to `max_steps`);
/// - bottom: mean (left) and p99 (right) error against mean fetches spent, each method with its own
///   finish: one curve per method over its budgets (log; errors at or below 1e-6 texel are drawn
///   on the axis floor, labelled exact).
/// Without a usable font the labels are left out and the curves are still drawn.
void write_compare_plot(const std::vector<PlotSeries>& series, int max_steps, const std::string& path);

}  // namespace reliefdf::cli
