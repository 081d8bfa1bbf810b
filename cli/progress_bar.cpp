#include "progress_bar.h"

#include <unistd.h>

#include <cstdio>

namespace reliefdf::cli {

ProgressBar::ProgressBar(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO)) {}

ProgressBar::~ProgressBar() {
    if (drawn_) std::fputs("\r\033[K", stderr);  // leave no bar behind
}

void ProgressBar::update(std::string_view label, int done, int total) {
    if (!enabled_ || total <= 0) return;
    std::lock_guard lock(mutex_);
    if (label != label_) {
        label_ = label;
        last_percent_ = -1;
    }
    const int percent = int(100LL * done / total);
    if (percent == last_percent_) return;
    last_percent_ = percent;
    constexpr int width = 40;
    const int filled = width * percent / 100;
    std::string bar(std::size_t(filled), '#');
    bar.append(std::size_t(width - filled), '.');
    std::fprintf(stderr, "\r\033[K%s [%s] %3d%%", label_.c_str(), bar.c_str(), percent);
    std::fflush(stderr);
    drawn_ = true;
}

}  // namespace reliefdf::cli
