#pragma once
// Box-level baselines (model.kind != importance_net) as a run folder holds them:
//   RUN/model.json   {"format": "toi-box-model", "version": 1, "kind", "feature_set",
//                     "config" (the resolved YAML), "state" (the learner's own state)}
// and their scores of clips. Fitting is train's (train/baseline_run.h); reading, writing and
// scoring are here, below both training and inference. No LibTorch, no OpenCV of its own
// (the saliency row reads frames through prep/saliency.h).
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "baselines/box_model.h"
#include "config/experiment.h"
#include "data/types.h"
#include "eval/report.h"

namespace toi::run {

// The learner of config.model.kind, with the run's seed and threads; nullptr for the
// training-free saliency row (scored from the frames).
std::unique_ptr<baselines::BoxModel> make_learner(const ExperimentConfig& config);
baselines::BaselineConfig learner_config(const ExperimentConfig& config);

// The features `model` reads ("box", "ohnbar"), or "saliency:<method>" for the saliency row.
std::string feature_set_of(const baselines::BoxModel* model, const ExperimentConfig& config);

// Each loaded drive's frame size by id; throws toi::Error for a drive that was not loaded.
std::function<baselines::FrameSize(const std::string&)> frame_sizes(const std::vector<data::Drive>& drives);

// The feature table of `clips` that `model` reads (frame sizes from `drives`).
baselines::FeatureTable feature_table(const baselines::BoxModel& model, const ExperimentConfig& config,
                                      const std::vector<data::Drive>& drives,
                                      const std::vector<const data::Clip*>& clips);

// Scores of `clips` by `model` (nullptr: the saliency row), one per object in clip order.
std::vector<eval::ScoredObject> score_with(const baselines::BoxModel* model, const ExperimentConfig& config,
                                           const std::vector<data::Drive>& drives,
                                           const std::vector<const data::Clip*>& clips);

// Writes RUN/model.json atomically (`model` nullptr: the saliency row's method).
void write_box_model(const std::string& run_dir, const ExperimentConfig& config, const baselines::BoxModel* model);

// Reads the learner saved in RUN/model.json back (nullptr for the saliency row). Throws
// toi::Error naming the file when it is missing, malformed or of another kind than
// config.model.kind.
std::unique_ptr<baselines::BoxModel> read_box_model(const std::string& run_dir, const ExperimentConfig& config);

// Scores `clips` with the baseline saved in `run_dir` (read_box_model, then score_with).
std::vector<eval::ScoredObject> score_box_baseline(const ExperimentConfig& config, const std::string& run_dir,
                                                   const std::vector<data::Drive>& drives,
                                                   const std::vector<const data::Clip*>& clips);

}  // namespace toi::run
