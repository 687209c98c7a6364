#pragma once
// Box-level baselines (model.kind != importance_net) in the same harness as the paper's network:
// the same run folders, data, splits, metrics and commands (`toi train`, `toi eval`, `toi cv`,
// `toi ablate`, `toi predict`). A baseline is fitted once on the features of the training clips
// (src/baselines; heuristics need no fit) instead of by gradient steps, and its state lives in
//   RUN/model.json   {"format": "toi-box-model", "version": 1, "kind", "feature_set",
//                     "config" (the resolved YAML), "state" (the learner's own state)}
// written atomically in place of RUN/checkpoint.pt. RUN/config.yaml, RUN/split.txt and
// RUN/metrics.jsonl (one line, `epoch` 1, with the test metrics) are as for any run.
#include <string>
#include <vector>

#include "config/experiment.h"
#include "data/types.h"
#include "eval/report.h"
#include "train/trainer.h"

namespace toi::train {

// True for every model.kind but importance_net.
bool is_box_baseline(const model::ModelConfig& config);

// RUN/model.json.
std::string box_model_path(const std::string& run_dir);

// Fits the baseline of config.model.kind on the training clips of the run's split and scores
// the test clips. With request.resume, a run whose model.json exists is only read back (its
// config must equal `config`, as for a resumed network run). Throws toi::Error on bad input.
TrainResult fit_box_baseline(const ExperimentConfig& config, const TrainRequest& request,
                             const TrainHooks& hooks);

// Scores `clips` with the baseline saved in `run_dir`. Throws toi::Error when the run holds no
// model.json, or one of another kind than config.model.kind.
std::vector<eval::ScoredObject> score_box_baseline(const ExperimentConfig& config,
                                                   const std::string& run_dir,
                                                   const std::vector<data::Drive>& drives,
                                                   const std::vector<const data::Clip*>& clips);

}  // namespace toi::train
