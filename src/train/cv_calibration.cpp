#include "train/cv_calibration.h"

#include <sstream>

#include "core/error.h"
#include "eval/metrics.h"

namespace toi::train {
namespace {

using eval::labels_of;
using eval::scores_of;

// Every fold's test scores mapped by the calibration `method` fitted on its inner scores
// ("none": as they are), pooled in fold order.
std::vector<double> mapped_scores(const std::vector<FoldScores>& folds, const std::string& method) {
  std::vector<double> out;
  for (const auto& f : folds) {
    if (f.inner.empty()) throw Error("cv: an outer fold has no inner out-of-fold scores to calibrate on");
    const std::vector<double> test = scores_of(f.test);
    if (method == "none") {
      out.insert(out.end(), test.begin(), test.end());
      continue;
    }
    const eval::ScoreCalibration map = eval::fit_calibration(method, scores_of(f.inner), labels_of(f.inner));
    for (double s : test) out.push_back(map.apply(s));
  }
  return out;
}

}  // namespace

std::vector<CvCalibrationRow> cv_calibration(const std::vector<FoldScores>& folds) {
  std::vector<int> labels;
  for (const auto& f : folds) {
    const auto l = labels_of(f.test);
    labels.insert(labels.end(), l.begin(), l.end());
  }
  std::vector<CvCalibrationRow> rows;
  for (const std::string method : {"none", "platt", "isotonic"}) {
    const std::vector<double> scores = mapped_scores(folds, method);
    rows.push_back({method, eval::expected_calibration_error(scores, labels), eval::average_precision(scores, labels),
                    eval::reliability_bins(scores, labels)});
  }
  return rows;
}

std::string cv_calibration_markdown(const std::vector<CvCalibrationRow>& rows, const std::string& png) {
  std::ostringstream md;
  md << "## Calibration (out of fold)\n\n"
     << "Each outer fold's test scores mapped by a calibration fitted on the chosen candidate's inner "
        "out-of-fold scores (its training drives, scored by models that did not see them); ECE over "
     << eval::kCalibrationBins << " equal-width bins, pooled over every outer test object. Each fold's "
        "map keeps its ranking; the pooled AP moves only because the folds' maps differ.\n\n";
  std::vector<std::vector<std::string>> table{{"calibration", "ECE", "pooled AP"}};
  for (const auto& r : rows) table.push_back({r.method, eval::format_percent(r.ece), eval::format_percent(r.ap)});
  md << eval::aligned_table(table);
  if (!png.empty()) md << "\nReliability diagram: `" << png << "`\n";
  return md.str() + "\n";
}

}  // namespace toi::train
