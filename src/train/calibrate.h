#pragma once
// `toi calibrate --run RUN`: the activation ranges of a trained run's backbones over frames of
// its training split, written to RUN/int8_calibration.json (run/int8_calibration.h), so that
// `--set model.precision=int8` (eval) or `toi predict --precision auto|int8` runs the backbones
// in int8. Deterministic: the same run, data and frame count give the same file.
#include <optional>
#include <string>

#include "config/experiment.h"
#include "eval/report.h"
#include "train/run_data.h"

namespace toi::train {

struct CalibrateRequest {
  std::string run_dir;
  DataSources sources;  // annotations, raw, and the prepared cache (the images)
  int frames = 32;      // training frames (evenly spaced clip end frames); each gives V, M, G
  std::string check;    // test | train | all: then score that split in fp32 and in int8 (CheckResult)
};

// The same trained run scored with fp32 and with int8 backbones on one split: what int8 costs.
struct CheckResult {
  std::string split;
  int drives = 0;
  int64_t objects = 0;
  double ap_fp32 = 0, ap_int8 = 0;
  eval::Interval difference_ci;  // paired drive-bootstrap 95 % CI of AP(int8) - AP(fp32)
  double max_score_deviation = 0, p99_score_deviation = 0, mean_score_deviation = 0;  // |int8 - fp32| per object
  bool full_range = true;  // 8-bit activations (VNNI) or 7-bit
};

struct CalibrateSummary {
  std::string path;     // the file written
  int images = 0;       // frames used per backbone
  int backbones = 0;    // backbones calibrated
  double seconds = 0;
  std::optional<CheckResult> check;
};

CalibrateSummary calibrate_run(const ExperimentConfig& config, const CalibrateRequest& request);

std::string check_json(const CheckResult& check);  // {"split", "ap_fp32", "ap_int8", "difference_ci95", ...}

}  // namespace toi::train
