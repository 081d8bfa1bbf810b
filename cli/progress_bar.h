#pragma once
// A one-line progress bar on stderr, drawn only when stderr is a terminal. Hand-written: Debian 12
// packages no maintained C++ progress-bar library.

#include <mutex>
#include <string>

namespace reliefdf::cli {

class ProgressBar {
public:
    ProgressBar(std::string label, bool enabled);
    ~ProgressBar();
    void update(int done, int total);  // thread-safe

private:
    std::string label_;
    bool enabled_;
    bool drawn_ = false;
    int last_percent_ = -1;
    std::mutex mutex_;
};

}  // namespace reliefdf::cli
