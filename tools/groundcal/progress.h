// A progress bar on stderr for the verbs that work frame by frame (detect): frames done of the
// total, frames per second, time left. It shows only on a terminal, only once the run has taken
// a second, and redraws at most five times a second; Finish() ends its line.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>

namespace groundcal::cli {

class ProgressBar {
 public:
  // `total` frames (nullopt: unknown, then no time left is shown); `enabled` false: silent.
  ProgressBar(const char* what, std::optional<std::size_t> total, bool enabled)
      : what_(what), total_(total), enabled_(enabled && isatty(STDERR_FILENO) != 0) {}
  ~ProgressBar() { Finish(); }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void Update(std::size_t done) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const bool last_frame = total_ && done >= *total_;  // drawn, so that the bar ends full
    if (elapsed < 1.0 || (shown_ && !last_frame && now - last_ < std::chrono::milliseconds(200))) {
      return;
    }
    last_ = now;
    shown_ = true;
    const double rate = done / elapsed;
    std::string line = std::string("\r") + what_ + " ";
    char text[160];
    if (total_ && *total_ > 0) {
      constexpr int kWidth = 24;
      const int filled = static_cast<int>(kWidth * std::min<double>(1.0, double(done) / *total_));
      line += "[" + std::string(filled, '#') + std::string(kWidth - filled, '.') + "] ";
      const double left = rate > 0.0 && done <= *total_ ? (*total_ - done) / rate : 0.0;
      std::snprintf(text, sizeof text, "%zu/%zu frames, %.1f frames/s, %.0f s left   ", done,
                    *total_, rate, left);
    } else {
      std::snprintf(text, sizeof text, "%zu frames, %.1f frames/s   ", done, rate);
    }
    line += text;
    std::fputs(line.c_str(), stderr);
    std::fflush(stderr);
  }
  // Ends the bar's line (when it was shown); called by the destructor too.
  void Finish() {
    if (!shown_) return;
    std::fputc('\n', stderr);
    shown_ = false;
    enabled_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  const char* what_;
  std::optional<std::size_t> total_;
  bool enabled_;
  bool shown_ = false;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = start_;
};

}  // namespace groundcal::cli
