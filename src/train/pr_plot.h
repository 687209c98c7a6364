#pragma once
// The precision-recall curve as a PNG (OpenCV drawing): axes with ticks and labels, the step
// curve whose area is the AP, and a legend with the AP.
#include <string>
#include <vector>

#include "eval/metrics.h"

namespace toi::train {

struct PrCurveSeries {
  std::string label;               // legend text before the AP, e.g. "this run"
  std::vector<eval::PrPoint> curve;  // eval::pr_curve()
  double ap = 0;                   // eval::average_precision() (NaN: "n/a")
};

// Draws the series (one colour each) on a width x height canvas and writes it atomically.
// Throws toi::Error naming the path when it cannot be encoded or written.
void write_pr_curve_png(const std::string& path, const std::vector<PrCurveSeries>& series,
                        const std::string& title, int width = 800, int height = 640);

}  // namespace toi::train
