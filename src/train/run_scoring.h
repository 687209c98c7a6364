#pragma once
// Scores clips with any trained run folder, whatever its model.kind: the network's
// RUN/checkpoint.pt, a box-level baseline's RUN/model.json or an ensemble's members
// (RUN/ensemble.json); then each track's scores are smoothed by model.smooth
// (eval/smoothing.h). `toi eval`, `toi cv`, ensembles and `toi predict` of clip-scored runs
// all score through here.
#include <string>
#include <vector>

#include "config/experiment.h"
#include "data/types.h"
#include "eval/report.h"
#include "prep/cache.h"

namespace toi::train {

struct RunScoringOptions {
  const prep::PreparedCache* cache = nullptr;  // prepared inputs (networks that read images)
  bool progress = false;
  std::string label = "scoring";
};

// True for the kinds scored here a clip set at a time, with no one network to stream: the
// box-level baselines and ensembles.
bool is_clip_scored(const model::ModelConfig& config);

// The file that holds a trained run of config.kind: RUN/ensemble.json, RUN/model.json or
// RUN/checkpoint.pt.
std::string trained_state_path(const std::string& run_dir, const model::ModelConfig& config);

// Objects come out in clip order, then clip.objects order. Throws toi::Error when the run holds
// no trained state of config.model.kind, or the model reads images and there is no cache.
std::vector<eval::ScoredObject> score_run_clips(const ExperimentConfig& config, const std::string& run_dir,
                                                const std::vector<data::Drive>& drives,
                                                const std::vector<const data::Clip*>& clips,
                                                const RunScoringOptions& options = {});

// The same before model.smooth: the model's own scores.
std::vector<eval::ScoredObject> score_run_clips_raw(const ExperimentConfig& config, const std::string& run_dir,
                                                    const std::vector<data::Drive>& drives,
                                                    const std::vector<const data::Clip*>& clips,
                                                    const RunScoringOptions& options = {});

}  // namespace toi::train
