#pragma once
// How calibrated a nested cross-validation's scores are, before and after a calibration, at no
// extra training: each outer fold's test scores are mapped by a calibration (platt, isotonic;
// eval/score_calibration.h) fitted on the chosen candidate's inner out-of-fold scores, which are
// scores of that fold's training drives by models that did not see them, as eval.calibration
// fits a run on. So every ECE below is of drives that no map was fitted on. `toi cv --select`
// reports it in cv.md / cv.json and draws OUT/reliability.png.
#include <string>
#include <vector>

#include "eval/report.h"
#include "eval/score_calibration.h"

namespace toi::train {

// One outer fold: the chosen candidate's inner out-of-fold objects and the fold's test objects.
struct FoldScores {
  std::vector<eval::ScoredObject> inner, test;
};

struct CvCalibrationRow {
  std::string method;  // none | platt | isotonic
  double ece = 0;      // pooled over every outer test object
  double ap = 0;       // pooled AP after the per-fold maps (each fold's ranking is unchanged)
  std::vector<eval::ReliabilityBin> bins;
};

// Rows none, platt, isotonic. Throws toi::Error when a fold has no inner objects.
std::vector<CvCalibrationRow> cv_calibration(const std::vector<FoldScores>& folds);

// cv.md's section: a row a method (ECE, pooled AP), and where the diagram is.
std::string cv_calibration_markdown(const std::vector<CvCalibrationRow>& rows, const std::string& png);

}  // namespace toi::train
