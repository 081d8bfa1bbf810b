#pragma once
// A one-line progress bar on stderr, drawn only when stderr is a terminal. Hand-written: Debian 12
// packages no maintained C++ progress-bar library.

#include <mutex>
#include <string>
#include <string_view>

namespace reliefdf::cli {

class ProgressBar {
public:
    explicit ProgressBar(bool enabled);
    ~ProgressBar();
    /// Draws `label [####....]  42%`; a new label starts a new bar on the same line. Thread-safe.
    void update(std::string_view label, int done, int total);

private:
    std::string label_;
    bool enabled_;
    bool drawn_ = false;
    int last_percent_ = -1;
    std::mutex mutex_;
};

}  // namespace reliefdf::cli
