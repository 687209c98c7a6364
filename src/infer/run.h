#pragma once
// A model ready for inference: a `toi train` run folder or a randomly initialised model.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "baselines/cues.h"
#include "eval/score_calibration.h"
#include "infer/predict.h"
#include "infer/streaming_estimator.h"
#include "model/importance_net.h"

namespace toi::infer {

// A model ready for inference and the config it belongs to.
struct LoadedModel {
  ExperimentConfig config;
  model::ImportanceNet net{nullptr};
  std::string checkpoint;  // the loaded file; empty when randomly initialised
  std::string run_dir;     // the run folder (empty when randomly initialised)
  std::string precision;   // what load_model chose and why (infer/precision.h)
  bool box_baseline = false;  // config.model.kind is a box-level baseline or an ensemble: no
                              // network (net is null); RUN/model.json or RUN/ensemble.json scores
                              // the boxes, a drive at once (box_baseline_frames.h)
  std::optional<baselines::CueReference> cue_reference;  // RUN/cue_reference.json of a network
                                                         // run that has one (its reasons read it)
  std::optional<eval::ScoreCalibration> calibration;  // RUN/score_calibration.json when the config's
                                                      // eval.calibration is not none: maps the final
                                                      // scores (after model.smooth), every kind
};

// A streaming estimator of the loaded network, with its cue reference and its score calibration
// when it has them.
std::unique_ptr<StreamingEstimator> make_estimator(const LoadedModel& model);

// run_dir: a `toi train` folder (RUN/config.yaml + RUN/checkpoint.pt, or RUN/model.json for a
// box-level baseline): its config with
// `overrides` ("section.key=value") applied, weights loaded strictly. Empty run_dir: `config`
// as given, weights randomly initialised from train.seed (for tests and benchmarks).
// The run's score calibration is opened here, once (run/run_scoring.h: open_calibration).
// Throws toi::Error naming the missing or mismatched file.
// precision: infer/precision.h (`config` keeps the config's; `auto` picks the fastest the run and
// CPU support); int8 installs RUN/int8_calibration.json's backbones.
LoadedModel load_model(const std::string& run_dir, const ExperimentConfig& config,
                       const std::vector<std::string>& overrides = {}, const std::string& precision = "config");

// The body of `toi predict` with a loaded model (predict.h).
PredictSummary predict(const PredictRequest& request, LoadedModel& model);

}  // namespace toi::infer
