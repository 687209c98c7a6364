#pragma once
// A terminal progress bar with rate and ETA, written to stderr. Redraws at most 10 times a
// second on a terminal, and prints a plain line every 10 % when stderr is not a terminal.
#include <chrono>
#include <cstdint>
#include <string>

namespace toi {

class ProgressBar {
 public:
  // total: number of steps (0 = unknown); label: shown before the bar; unit: e.g. "frames".
  ProgressBar(std::string label, int64_t total, std::string unit = "it", bool enabled = true);
  ~ProgressBar();
  void advance(int64_t steps = 1);
  void set_postfix(std::string text);  // e.g. "loss 0.213"
  void finish();

 private:
  void draw(bool force);
  std::string label_, unit_, postfix_;
  int64_t total_ = 0, done_ = 0;
  bool enabled_ = true, tty_ = false, finished_ = false;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace toi
