#include "compare_plot.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>

#include "image_output.h"

namespace reliefdf::cli {
namespace {

using AX = OIIO::ImageBufAlgo::TextAlignX;
using AY = OIIO::ImageBufAlgo::TextAlignY;

const float kGrey[3] = {0.6f, 0.6f, 0.6f};
const float kBlack[3] = {0.1f, 0.1f, 0.1f};

/// Okabe & Ito's colour-blind-safe palette.
const float kPalette[][3] = {{0.00f, 0.45f, 0.70f}, {0.90f, 0.62f, 0.00f}, {0.00f, 0.62f, 0.45f}, {0.84f, 0.37f, 0.00f}, {0.80f, 0.47f, 0.65f}, {0.34f, 0.71f, 0.91f}, {0.94f, 0.89f, 0.26f}, {0.0f, 0.0f, 0.0f}};

/// The canvas: the image and its label font.
struct Canvas {
    OIIO::ImageBuf& image;
    std::string font;
    void text(int x, int y, const std::string& s, int size, AX align) const {
        OIIO::ImageBufAlgo::render_text(image, x, y, s, size, font, kBlack, align, AY::Center);
    }
    void line(int x0, int y0, int x1, int y1, const float* rgb) const {
        OIIO::ImageBufAlgo::render_line(image, x0, y0, x1, y1, OIIO::cspan<float>(rgb, 3));
    }
};

/// One panel: its pixel box, and how data map into it (x linear; y linear or log10).
struct Panel {
    int left, top, width, height;
    double x0, x1;
    double y0, y1;  ///< data range of y; for a log panel, decades (log10 of the value)
    bool log_y;

    int bottom() const { return top + height; }
    int px(double x) const { return left + int(std::lround((x - x0) / (x1 - x0) * width)); }
    int py(double y) const {
        const double v = log_y ? std::log10(std::max(y, std::pow(10.0, y0))) : y;
        return bottom() - int(std::lround((std::min(v, y1) - y0) / (y1 - y0) * height));
    }
    void frame(const Canvas& c, const std::string& title, const std::string& x_label) const {
        c.line(left, bottom(), left + width, bottom(), kGrey);
        c.line(left, top, left, bottom(), kGrey);
        c.text(left + width / 2, top - 18, title, 15, AX::Center);
        c.text(left + width / 2, bottom() + 38, x_label, 14, AX::Center);
    }
    void x_tick(const Canvas& c, double x, const std::string& label) const {
        c.line(px(x), bottom(), px(x), bottom() + 5, kGrey);
        c.text(px(x), bottom() + 16, label, 13, AX::Center);
    }
    void y_tick(const Canvas& c, double y, const std::string& label) const {
        c.line(left - 5, py(y), left, py(y), kGrey);
        c.text(left - 8, py(y), label, 13, AX::Right);
    }
    void decade_ticks(const Canvas& c, const std::string& floor_label = "") const {
        for (int d = int(y0); d <= int(y1); ++d)
            y_tick(c, std::pow(10.0, d), d == int(y0) && !floor_label.empty() ? floor_label : "1e" + std::to_string(d));
    }
};

/// A polyline `width` pixels either side, so that coinciding curves drawn earlier stay visible.
void polyline(const Canvas& c, const std::vector<std::pair<int, int>>& points, const float* rgb, int width) {
    for (std::size_t i = 1; i < points.size(); ++i)
        for (int o = -width; o <= width; ++o)
            c.line(points[i - 1].first, points[i - 1].second + o, points[i].first, points[i].second + o, rgb);
}

/// The smallest power of ten at or above `value` (at least 10^`floor`), as a decade.
double decade_above(double value, int floor) { return std::max(double(floor), std::ceil(std::log10(std::max(value, 1e-300)))); }

constexpr int kExactDecade = -6;  // errors at or below 1e-6 texel are exact for any renderer

}  // namespace

void write_compare_plot(const std::vector<PlotSeries>& series, int max_steps, const std::string& path) {
    constexpr int W = 1000, H = 860, pad_left = 70, gap = 80, panel_w = (W - pad_left - gap - 30) / 2, panel_h = 300;
    OIIO::ImageBuf image(OIIO::ImageSpec(W, H, 3, OIIO::TypeDesc::UINT8));
    const float white[3] = {1, 1, 1};
    OIIO::ImageBufAlgo::fill(image, white);
    const Canvas c{image, label_font()};
    const int row0 = 40, row1 = row0 + panel_h + 90;
    const int col0 = pad_left, col1 = pad_left + panel_w + gap;

    // Top left: error after k fixed steps, decades from 1e-3 up to the largest error after one step.
    double max_after = 1e-2;
    int curve_steps = 1;
    for (const PlotSeries& s : series)
        if (!s.error_after_k.empty()) {
            max_after = std::max(max_after, s.error_after_k.front());
            curve_steps = std::max(curve_steps, int(s.error_after_k.size()));
        }
    const Panel fixed{col0, row0, panel_w, panel_h, 1, double(std::max(curve_steps, 2)), -3, decade_above(max_after, -2), true};
    fixed.frame(c, "fixed steps, no finish: mean |t - t_exact| (texels, log)",
                "k (steps; POM: linear samples, relaxed cones: cone steps)");
    fixed.decade_ticks(c);
    for (int k : {1, 8, 16, 24, 32})
        if (k <= curve_steps) fixed.x_tick(c, k, std::to_string(k));

    // Top right: the converge-mode step histograms, shares up to the highest bar of any method.
    std::vector<std::vector<double>> hists;
    double peak = 1e-9;
    for (const PlotSeries& s : series) {
        std::vector<double> hist(std::size_t(max_steps) + 1, 0);
        for (int steps : s.converge_steps) hist[std::size_t(std::clamp(steps, 0, max_steps))] += 1;
        for (double& h : hist) h /= double(std::max<std::size_t>(1, s.converge_steps.size()));
        peak = std::max(peak, *std::max_element(hist.begin(), hist.end()));
        hists.push_back(std::move(hist));
    }
    const Panel histogram{col1, row0, panel_w, panel_h, 0, double(std::max(max_steps, 1)), 0, peak, false};
    histogram.frame(c, "converge mode: share of rays by step count", "steps to converge");
    for (int s : {0, max_steps / 4, max_steps / 2, 3 * max_steps / 4, max_steps}) histogram.x_tick(c, s, std::to_string(s));
    for (double share : {0.0, peak / 2, peak}) histogram.y_tick(c, share, std::to_string(int(std::lround(100 * share))) + "%");

    // Bottom: error against fetches, each method with its own finish.
    double max_fetches = 1, max_budget_error = 1e-2;
    for (const PlotSeries& s : series)
        for (const BudgetPoint& p : s.budget) {
            max_fetches = std::max(max_fetches, p.mean_fetches);
            max_budget_error = std::max({max_budget_error, p.mean_error, p.p99_error});
        }
    const double fetch_axis = std::ceil(max_fetches / 20) * 20;
    const double top_decade = decade_above(max_budget_error, -2);
    const Panel mean_panel{col0, row1, panel_w, panel_h, 0, fetch_axis, double(kExactDecade), top_decade, true};
    const Panel p99_panel{col1, row1, panel_w, panel_h, 0, fetch_axis, double(kExactDecade), top_decade, true};
    mean_panel.frame(c, "with each finish: mean |t - t_exact| (texels, log)", "mean fetches per ray");
    p99_panel.frame(c, "with each finish: p99 |t - t_exact| (texels, log)", "mean fetches per ray");
    for (const Panel* panel : {&mean_panel, &p99_panel}) {
        panel->decade_ticks(c, "exact");
        for (int i = 0; i <= 4; ++i) panel->x_tick(c, fetch_axis * i / 4, std::to_string(int(fetch_axis * i / 4)));
    }

    // Methods often coincide (refined = donnelly on most maps), so earlier ones are drawn wider and
    // later ones on top: every curve stays visible.
    constexpr std::size_t kColours = std::size(kPalette);
    for (std::size_t m = 0; m < series.size(); ++m) {
        const PlotSeries& s = series[m];
        const float* rgb = kPalette[m % kColours];
        const int width = int(std::min<std::size_t>(series.size() - 1 - m, 3));
        std::vector<std::pair<int, int>> points;
        for (std::size_t k = 0; k < s.error_after_k.size(); ++k) points.emplace_back(fixed.px(double(k + 1)), fixed.py(s.error_after_k[k]));
        polyline(c, points, rgb, width);
        points.clear();
        for (int step = 0; step <= max_steps; ++step) points.emplace_back(histogram.px(step), histogram.py(hists[m][std::size_t(step)]));
        polyline(c, points, rgb, width);
        for (const auto& [panel, value] : {std::pair{&mean_panel, &BudgetPoint::mean_error}, std::pair{&p99_panel, &BudgetPoint::p99_error}}) {
            points.clear();
            for (const BudgetPoint& p : s.budget) points.emplace_back(panel->px(p.mean_fetches), panel->py(p.*value));
            polyline(c, points, rgb, width);
            for (const auto& [x, y] : points)  // a dot per budget
                OIIO::ImageBufAlgo::fill(image, OIIO::cspan<float>(rgb, 3), OIIO::ROI(x - 2, x + 3, y - 2, y + 3));
        }
        // Legend along the bottom: a swatch and the method's name.
        const int lx = col0 + int(m) * 150, ly = H - 24;
        OIIO::ImageBufAlgo::fill(image, OIIO::cspan<float>(rgb, 3), OIIO::ROI(lx, lx + 24, ly - 6, ly + 6));
        c.text(lx + 30, ly, s.name, 14, AX::Left);
    }
    write_png(image, path);
}

}  // namespace reliefdf::cli
