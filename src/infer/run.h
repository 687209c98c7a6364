#pragma once
// A model ready for inference: a `toi train` run folder or a randomly initialised model.
#include <string>
#include <vector>

#include "config/experiment.h"
#include "infer/predict.h"
#include "model/importance_net.h"

namespace toi::infer {

// A model ready for inference and the config it belongs to.
struct LoadedModel {
  ExperimentConfig config;
  model::ImportanceNet net{nullptr};
  std::string checkpoint;  // the loaded file; empty when randomly initialised
};

// run_dir: a `toi train` folder (RUN/config.yaml + RUN/checkpoint.pt): its config with
// `overrides` ("section.key=value") applied, weights loaded strictly. Empty run_dir: `config`
// as given, weights randomly initialised from train.seed (for tests and benchmarks).
// Throws toi::Error naming the missing or mismatched file.
LoadedModel load_model(const std::string& run_dir, const ExperimentConfig& config,
                       const std::vector<std::string>& overrides = {});

// The body of `toi predict` with a loaded model (predict.h).
PredictSummary predict(const PredictRequest& request, LoadedModel& model);

}  // namespace toi::infer
