#pragma once
// A progress bar for the frame loops of the CLI (run, bench, synth, calibrate): on a
// terminal it redraws in place each percent with the frames per second; in a log (stderr
// not a terminal) it prints a plain line every 10 %.
#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <string>

namespace hulltrack::cli {

class ProgressBar {
 public:
  ProgressBar(bool enabled, std::string label)
      : enabled_(enabled),
        terminal_(isatty(STDERR_FILENO)),
        label_(std::move(label)),
        start_(Clock::now()) {}

  // `total` < 0: unknown length; then a line every 50 frames (every frame on a terminal).
  // `detail`, when given, ends the line (say, how many frames showed the board).
  void operator()(int done, int total, const std::string& detail = {}) {
    const std::string tail = detail.empty() ? "" : ", " + detail;
    if (!enabled_) return;
    const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    const double fps = seconds > 0 ? done / seconds : 0.0;
    if (total <= 0) {
      if (!terminal_ && done % 50 != 0) return;
      fmt::print(stderr, "{}{}: {} frames, {:.1f} frames/s{}{}", terminal_ ? "\r" : "", label_,
                 done, fps, tail, terminal_ ? "" : "\n");
      open_ = terminal_;
      return;
    }
    const int percent = 100 * done / total;
    const int step = terminal_ ? 1 : 10;
    if (percent / step == last_ / step && done != total) return;
    last_ = percent;
    const int width = 40, filled = width * done / total;
    fmt::print(stderr, "{}{} [{}{}] {:3d}% {}/{} frames, {:.1f} frames/s{}{}",
               terminal_ ? "\r" : "", label_, std::string(filled, '#'),
               std::string(width - filled, '.'), percent, done, total, fps, tail,
               terminal_ && done != total ? "" : "\n");
    open_ = terminal_ && done != total;
  }
  // Ends a line left open on a terminal (a run that stopped before its total).
  void finish() {
    if (open_) fmt::print(stderr, "\n");
    open_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_, terminal_;
  bool open_ = false;  // a terminal line without its newline yet
  std::string label_;
  int last_ = -1;
  Clock::time_point start_;
};

}  // namespace hulltrack::cli
