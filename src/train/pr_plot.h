#pragma once
// The evaluation's plots as PNGs (OpenCV drawing), axes with ticks and labels over [0, 1]:
// the precision-recall curve (the step curve whose area is the AP, a legend with the AP), and the
// reliability diagram (each bin's fraction important against its mean score beside the
// diagonal, the objects of every bin under the axis, a legend with the ECE).
#include <string>
#include <vector>

#include "eval/metrics.h"
#include "eval/score_calibration.h"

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

struct ReliabilitySeries {
  std::string label;                        // legend text before the ECE, e.g. "isotonic"
  std::vector<eval::ReliabilityBin> bins;   // eval::reliability_bins()
  double ece = 0;                           // eval::expected_calibration_error()
};

// Draws the series (one colour each, as the PR curve's) and writes the PNG atomically. Throws
// toi::Error naming the path when it cannot be encoded or written.
void write_reliability_png(const std::string& path, const std::vector<ReliabilitySeries>& series,
                           const std::string& title, int width = 800, int height = 760);

}  // namespace toi::train
