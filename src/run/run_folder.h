#pragma once
// A trained run folder (`toi train --out RUN`) and what it holds, by model.kind:
//   importance_net (and the network baselines)  RUN/checkpoint.pt   (model/weights.h)
//   box-level baselines                         RUN/model.json      (run/box_scoring.h)
//   ensemble                                    RUN/ensemble.json   (run/ensemble_scoring.h)
// beside RUN/config.yaml, RUN/split.txt and RUN/metrics.jsonl; with eval.calibration, also
// RUN/score_calibration.json (eval/score_calibration.h) and RUN/calibration/, the by-drive CV of
// the training drives it was fitted on (train/score_calibration_fit.h). Standard library only.
#include <string>

#include "model/config.h"

namespace toi::run {

std::string checkpoint_path(const std::string& run_dir);  // RUN/checkpoint.pt
std::string box_model_path(const std::string& run_dir);   // RUN/model.json
std::string ensemble_path(const std::string& run_dir);    // RUN/ensemble.json
std::string score_calibration_path(const std::string& run_dir);  // RUN/score_calibration.json
// RUN/members/<k + 1>: the run folder of an ensemble's member k (0-based).
std::string member_dir(const std::string& run_dir, size_t k);

// True for every model.kind scored from box features alone (RUN/model.json).
bool is_box_baseline(const model::ModelConfig& config);
bool is_ensemble(const model::ModelConfig& config);
// True for the kinds scored a clip set at a time, with no one network to stream: the box-level
// baselines and ensembles.
bool is_clip_scored(const model::ModelConfig& config);

// The file that holds a trained run of config.kind: RUN/ensemble.json, RUN/model.json or
// RUN/checkpoint.pt.
std::string trained_state_path(const std::string& run_dir, const model::ModelConfig& config);

// RUN holds trained state of any kind (a checkpoint, a fitted baseline or an ensemble).
bool has_trained_state(const std::string& run_dir);

// Throws toi::Error naming the file when RUN holds trained state of another kind than
// config.kind.
void check_holds_no_other_kind(const std::string& run_dir, const model::ModelConfig& config);

}  // namespace toi::run
