#pragma once
// Config of evaluation: metrics and reports.
#include "core/config_fields.h"

namespace toi::eval {

struct EvalConfig {
  double threshold = 0.5;  // important when score >= threshold (F1, accuracy)
  bool pr_curve = true;    // write pr_curve.png beside the report
  int bootstrap = 1000;    // drive resamples of the AP's 95 % confidence interval (0 = none)
  int bootstrap_seed = 0;  // seed of those resamples
  bool reasons = true;     // `toi eval`: explain the scores too (reasons.md; models of the box
                           // features: docs/reasons.md), checked against rules on synthetic sets

  template <class V>
  void visit(V& v) {
    v.field("threshold", threshold, "important when score >= threshold");
    v.field("pr_curve", pr_curve, "write a PR-curve PNG beside the report");
    v.field("bootstrap", bootstrap, "drive resamples of the AP's 95 % confidence interval (0 = none)");
    v.field("bootstrap_seed", bootstrap_seed, "seed of the drive resamples");
    v.field("reasons", reasons, "toi eval: explain every score by its top cue and check the reasons against a synthetic set's rules (reasons.md)");
  }
};

}  // namespace toi::eval
