#pragma once
// Box-level baselines (model.kind != importance_net) in the same harness as the paper's network:
// the same run folders, data, splits, metrics and commands (`toi train`, `toi eval`, `toi cv`,
// `toi ablate`, `toi predict`). A baseline is fitted once on the features of the training clips
// (src/baselines; heuristics need no fit) instead of by gradient steps; its state is written to
// RUN/model.json (run/box_scoring.h) in place of RUN/checkpoint.pt. RUN/config.yaml,
// RUN/split.txt and RUN/metrics.jsonl (one line, `epoch` 1, with the test metrics) are as for
// any run.
#include "config/experiment.h"
#include "train/trainer.h"

namespace toi::train {

// Fits the baseline of config.model.kind on the training clips of the run's split and scores
// the test clips. With request.resume, a run whose model.json exists is only read back (its
// config must equal `config`, as for a resumed network run). Throws toi::Error on bad input.
TrainResult fit_box_baseline(const ExperimentConfig& config, const TrainRequest& request,
                             const TrainHooks& hooks);

}  // namespace toi::train
