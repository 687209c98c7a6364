#pragma once
// Reasons of a trained run's scores (baselines/cues.h; docs/reasons.md): per object, each cue
// group's log-odds contribution to the model's own score (before model.smooth, which only mixes
// a track's past scores in) and the top group. By model.kind:
//   xgboost                              tree_shap (XGBoost's pred_contribs, exact)
//   heuristic, logreg, mlp (box set),    cue_shapley against RUN/cue_reference.json, every
//   the image-free network on the box    coalition of an object scored in one batched call
//   features alone, ensembles of these
// Networks that read images or box trajectories (use_geometry), Ohn-Bar's attribute features
// and the saliency row have no cue attribution (explain_unsupported says why).
//
//   RUN/cue_reference.json  {"format": "toi-cue-reference", "version": 1, "feature_names",
//                            "means", "yaw_rate_deg_s", "objects"}: the training objects' mean
//                            box features and yaw rate, written by training (write_cue_reference).
#include <string>
#include <vector>

#include "baselines/cues.h"
#include "config/experiment.h"
#include "data/types.h"

namespace toi::run {

struct RunExplanation {
  std::string method;                               // tree_shap | cue_shapley
  std::vector<baselines::CueAttribution> objects;   // clip order, then clip.objects order
};

// Why the run's model.kind has no cue attribution, or "" when it has one. For an ensemble, the
// first member that has none (members read from RUN/members/<k>/config.yaml, or from
// model.members when run_dir is empty).
std::string explain_unsupported(const ExperimentConfig& config, const std::string& run_dir = "");

// RUN/cue_reference.json from the training clips (their "box" features, frame sizes from
// `drives`), written atomically. No-op for a config that reads no box features and for an
// ensemble (its members write their own).
void write_cue_reference(const std::string& run_dir, const ExperimentConfig& config,
                         const std::vector<data::Drive>& drives, const std::vector<const data::Clip*>& train_clips);
// Throws toi::Error naming the file when it is missing ("retrain the run") or malformed.
baselines::CueReference read_cue_reference(const std::string& run_dir);

// The run's own (raw) scores of rows of box features, as score_run_clips_raw scores the objects
// those rows describe. Throws toi::Error with explain_unsupported's reason.
baselines::RowScorer run_row_scorer(const ExperimentConfig& config, const std::string& run_dir);

// The "box" feature rows of `clips` the run's models read, and each row's clip yaw rate.
struct ExplainedRows {
  baselines::FeatureTable table;
  std::vector<double> yaw_rate_deg_s;
};
ExplainedRows explained_rows(const ExperimentConfig& config, const std::string& run_dir,
                             const std::vector<data::Drive>& drives, const std::vector<const data::Clip*>& clips);

// Attributions of every object of `clips`. Throws toi::Error with explain_unsupported's reason.
RunExplanation explain_run_clips(const ExperimentConfig& config, const std::string& run_dir,
                                 const std::vector<data::Drive>& drives,
                                 const std::vector<const data::Clip*>& clips);

}  // namespace toi::run
