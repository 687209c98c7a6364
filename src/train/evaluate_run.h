#pragma once
// `toi eval`: scores a trained run's checkpoint on the train, test or all clips of the given
// drives, per drive and overall, and writes the outputs:
//   OUT/scores.csv    every object's score (drive,frame,obj_id,label,score)
//   OUT/metrics.json  overall and per-drive metrics
//   OUT/pr_curve.png  precision-recall curve with the AP in the legend
//   OUT/reliability.png  reliability diagram (15 bins), before and after the calibration when the
//                     run has one (eval.calibration); metrics.json and report.md hold the ECE
//   OUT/report.md     the result beside the paper's Table 2
//   OUT/reasons.md, reasons.json, reasons.csv  with eval.reasons, for models of the box features:
//                     every object's top cue and cue contributions (docs/reasons.md), checked
//                     against the rules of a synthetic set
// OUT = RUN/eval for the test split, RUN/eval-train or RUN/eval-all otherwise (or out_dir).
#include <string>
#include <vector>

#include "config/experiment.h"
#include "baselines/cues.h"
#include "eval/reasons.h"
#include "eval/report.h"
#include "eval/score_calibration.h"
#include "train/run_data.h"

namespace toi::train {

struct EvalRequest {
  std::string run_dir;
  DataSources sources;
  std::string split = "test";  // train | test (from RUN/split.txt) | all (every annotated frame)
  std::string out_dir;         // empty: the default above
  bool progress = true;
  bool write_outputs = true;
};

struct EvalRunResult {
  eval::Evaluation evaluation;
  std::vector<eval::ScoredObject> objects;
  std::vector<std::string> rules;   // per object: the rule that decided its label (synthetic sets; else empty)
  std::vector<std::string> drives;  // drives scored
  // eval.reasons, for models of the box features (run/explain.h): per object its top cue and the
  // cue contributions; the agreement with the rules on synthetic sets. Empty: not explained.
  std::string reasons_method;       // tree_shap | cue_shapley, or "" (not explained; reasons_skipped says why)
  std::string reasons_skipped;
  std::vector<std::string> reason_names;  // what the contributions are of (cue groups or guidance factors)
  std::vector<std::string> reasons;
  std::vector<baselines::CueAttribution> attributions;  // per object: bias + contributions = logit(raw score)
  eval::ReasonReport reason_report;
  eval::CalibrationReport calibration;  // ECE and reliability bins of the scores (and before the calibration)
  std::string out_dir;
  double seconds = 0;               // wall time of the scoring
  int64_t clips = 0;                // clips scored
};

// The run's config (RUN/config.yaml) with `overrides` ("section.key=value") applied on top;
// only eval.* and train.threads / train.batch_size may change what evaluation does.
ExperimentConfig run_config(const std::string& run_dir, const std::vector<std::string>& overrides);

// Metrics of scored objects per eval config: overall and per drive, and the drive-bootstrap 95 %
// CI of the AP (eval.bootstrap resamples; none when 0).
eval::Evaluation evaluate_objects(const std::vector<eval::ScoredObject>& objects,
                                  const eval::EvalConfig& config);

// Scores the run (a network's checkpoint, or a box-level baseline's model.json) on the clips of
// request.split and writes the outputs above.
EvalRunResult evaluate_run(const ExperimentConfig& config, const EvalRequest& request);

// The rule that decided each object's label, from the rule side files of a synthetic set
// (`toi synth`: ANNOTATIONS/../rules/DRIVE.txt beside ANNOTATIONS = .../annotations/toi); empty
// when there is no such folder. Throws toi::Error naming the file when a drive's file is missing
// or lacks a scored (frame, object).
std::vector<std::string> object_rules(const std::vector<eval::ScoredObject>& objects, const std::string& annotations_dir);

// metrics.json text: {"ap", "f1", "acc", "precision", "recall", "objects", "positives",
// "tp", "fp", "tn", "fn", "ap_ci95": [lo, hi], "ci_resamples", "threshold", "split", with
// `calibration` "calibration" (the method), "ece" and, when calibrated, "ece_uncalibrated",
// "per_drive": {id: {...}}, and on synthetic sets "per_rule": {rule: {..., "ap_ci95"}}} (NaN as null).
std::string evaluation_json(const eval::Evaluation& evaluation, const std::string& split,
                            const eval::CalibrationReport* calibration = nullptr);

}  // namespace toi::train
