#pragma once
// Config of evaluation: metrics and reports.
#include <string>

#include "core/config_fields.h"

namespace toi::eval {

struct EvalConfig {
  double threshold = 0.5;  // important when score >= threshold (F1, accuracy)
  bool pr_curve = true;    // write pr_curve.png and reliability.png beside the report
  int bootstrap = 1000;    // drive resamples of the AP's 95 % confidence interval (0 = none)
  int bootstrap_seed = 0;  // seed of those resamples
  bool reasons = true;     // `toi eval`: explain the scores too (reasons.md; models of the box
                           // features: docs/reasons.md), checked against rules on synthetic sets
  std::string calibration = "none";  // none | platt | isotonic: map scores to calibrated probabilities,
                                     // fitted at `toi train` on out-of-fold training scores
                                     // (eval/score_calibration.h; ranking and AP unchanged)
  int calibration_folds = 4;         // by-drive folds over the training drives for those scores

  template <class V>
  void visit(V& v) {
    v.field("threshold", threshold, "important when score >= threshold");
    v.field("pr_curve", pr_curve, "write the PR-curve and reliability-diagram PNGs beside the report");
    v.field("bootstrap", bootstrap, "drive resamples of the AP's 95 % confidence interval (0 = none)");
    v.field("bootstrap_seed", bootstrap_seed, "seed of the drive resamples");
    v.field("reasons", reasons, "toi eval: explain every score by its top cue and check the reasons against a synthetic set's rules (reasons.md)");
    v.choice("calibration", calibration, {"none", "platt", "isotonic"},
             "map the run's scores to calibrated probabilities (eval.threshold then applies to them), fitted by `toi "
             "train` on out-of-fold scores of a by-drive CV over the training drives; keeps the ranking and AP");
    v.field("calibration_folds", calibration_folds,
            "by-drive folds over the training drives whose out-of-fold scores fit eval.calibration (at least 2)");
  }
};

}  // namespace toi::eval
