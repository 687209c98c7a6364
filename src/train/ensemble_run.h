#pragma once
// model.kind: ensemble (run/ensemble_scoring.h). The members (model.members: config files of any
// kind: the network, XGBoost, logistic regression, the MLP, another ensemble ...) are each
// trained by their own trainer into RUN/members/<k>/, an ordinary run folder, on the ensemble's
// data and eval sections and its train.seed, so that one split, one cross-validation fold and
// one training seed hold for all of them. The run folder holds RUN/config.yaml, RUN/split.txt
// (member 1's), RUN/metrics.jsonl (one line: the test metrics) and RUN/ensemble.json, written
// atomically last, so an interrupted training resumes member by member.
#include "config/experiment.h"
#include "train/trainer.h"

namespace toi::train {

// Trains every member (resuming those already trained with request.resume), then writes
// RUN/ensemble.json and scores the test clips.
TrainResult fit_ensemble(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks);

}  // namespace toi::train
