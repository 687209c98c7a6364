#pragma once
// Scores clips with any trained run folder, whatever its model.kind: the network's
// RUN/checkpoint.pt, a box-level baseline's RUN/model.json or an ensemble's members
// (RUN/ensemble.json); then each track's scores are smoothed by model.smooth
// (eval/smoothing.h) and, with eval.calibration, mapped to calibrated probabilities by
// RUN/score_calibration.json (eval/score_calibration.h). `toi eval`, `toi cv`, ensembles and
// `toi predict` of clip-scored runs all score through here; the streaming estimator applies the
// same calibration after its own smoothing (infer/run.h: load_model opens it).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "data/types.h"
#include "eval/report.h"
#include "eval/score_calibration.h"
#include "model/importance_net.h"
#include "prep/cache.h"
#include "run/backbone_cache.h"
#include "run/batch_builder.h"
#include "run/run_folder.h"
#include "run/scoring.h"

namespace toi::run {

struct RunScoringOptions {
  const prep::PreparedCache* cache = nullptr;  // prepared inputs (networks that read images)
  bool progress = false;
  std::string label = "scoring";
};

// The run's final scores: raw, smoothed, calibrated (open_calibration, once, before scoring).
// Objects come out in clip order, then clip.objects order. Throws toi::Error when the run holds
// no trained state of config.model.kind, or the model reads images and there is no cache.
std::vector<eval::ScoredObject> score_run_clips(const ExperimentConfig& config, const std::string& run_dir,
                                                const std::vector<data::Drive>& drives,
                                                const std::vector<const data::Clip*>& clips,
                                                const RunScoringOptions& options = {});

// The same before the calibration (after model.smooth): what the calibration maps.
std::vector<eval::ScoredObject> score_run_clips_uncalibrated(const ExperimentConfig& config, const std::string& run_dir,
                                                             const std::vector<data::Drive>& drives,
                                                             const std::vector<const data::Clip*>& clips,
                                                             const RunScoringOptions& options = {});

// The same before model.smooth: the model's own scores.
std::vector<eval::ScoredObject> score_run_clips_raw(const ExperimentConfig& config, const std::string& run_dir,
                                                    const std::vector<data::Drive>& drives,
                                                    const std::vector<const data::Clip*>& clips,
                                                    const RunScoringOptions& options = {});

// The run's score calibration, RUN/score_calibration.json, read once: nullopt when
// eval.calibration is none (the file, if any, is then not read). Throws toi::Error naming the
// file when it is missing (the run was trained without it), malformed, or of another method than
// eval.calibration.
std::optional<eval::ScoreCalibration> open_calibration(const ExperimentConfig& config, const std::string& run_dir);
// Maps every object's score through `calibration` in place (nullopt: unchanged).
void calibrate_scores(std::vector<eval::ScoredObject>& objects,
                      const std::optional<eval::ScoreCalibration>& calibration);

// A network run opened for scoring: RUN/checkpoint.pt loaded (int8 backbones installed when the
// run has them), in eval mode, its batch builder and its frozen-map cache (null for networks that
// read no images). Throws toi::Error as score_run_clips.
struct OpenedNetwork {
  model::ImportanceNet net;
  std::unique_ptr<BatchBuilder> builder;    // on the heap: `maps` holds a reference to it
  std::unique_ptr<BackboneMapCache> maps;
};
OpenedNetwork open_network(const ExperimentConfig& config, const std::string& run_dir,
                           const std::vector<data::Drive>& drives, const RunScoringOptions& options);
// train.batch_size clips a batch, with the options' progress and label.
ScoringOptions scoring_options(const ExperimentConfig& config, const RunScoringOptions& options);

}  // namespace toi::run
