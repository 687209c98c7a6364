#pragma once
// Reasons of a trained run's scores (baselines/cues.h; docs/reasons.md): per object, each cue
// group's log-odds contribution to the model's own score (before model.smooth, which only mixes
// a track's past scores in) and the top group. By model.kind:
//   xgboost                              tree_shap (XGBoost's pred_contribs, exact)
//   heuristic, logreg, mlp (box set),    cue_shapley against RUN/cue_reference.json, every
//   the image-free network on the box    coalition of an object scored in one batched call
//   features alone, ensembles of these
//   the paper's network (any network     guidance_ablation: heads() again with each guidance
//   with DISG or TRG)                    factor it has switched off (model::Guidance): the
//                                        contribution of a factor is the log-odds its removal
//                                        takes off the score; the reason is the factor whose
//                                        removal lowers it most, `bottom_up` when none does.
//                                        The backbones and ROI stages run once; 1-3 extra
//                                        heads() passes.
// Networks with neither box features alone nor guidance (e.g. use_geometry without DISG / TRG),
// Ohn-Bar's attribute features and the saliency row have no reasons (explain_unsupported says why).
//
//   RUN/cue_reference.json  {"format": "toi-cue-reference", "version": 1, "feature_names",
//                            "means", "yaw_rate_deg_s", "objects"}: the training objects' mean
//                            box features and yaw rate, written by training (write_cue_reference).
#include <string>
#include <vector>

#include "baselines/cues.h"
#include "config/experiment.h"
#include "data/types.h"
#include "model/importance_net.h"
#include "prep/cache.h"

namespace toi::run {

struct RunExplanation {
  std::string method;                              // tree_shap | cue_shapley | guidance_ablation
  std::vector<std::string> names;                  // what the contributions are of: cue_names(),
                                                   // or the guidance factors (guidance_name)
  std::vector<baselines::CueAttribution> objects;  // clip order, then clip.objects order; .cues
                                                   // [names], bias + their sum = logit(raw score)
  std::vector<std::string> reasons;                // per object: the top one ("" none)
};

// What explaining a run reads, read once and passed on: its config, its folder, and for an
// ensemble its members' configs (RUN/members/<k>/config.yaml, or model.members when the folder is
// empty, e.g. before training).
struct ExplainedRun {
  ExperimentConfig config;
  std::string dir;
  std::vector<ExperimentConfig> members;  // ensembles only, in member order
};
// Throws toi::Error naming a member's config that cannot be read.
ExplainedRun open_explained_run(const ExperimentConfig& config, const std::string& run_dir = "");

// Why the run's model.kind has no cue attribution, or "" when it has one. For an ensemble, the
// first member that has none.
std::string explain_unsupported(const ExplainedRun& run);

// RUN/cue_reference.json from the training clips (their "box" features, frame sizes from
// `drives`), written atomically. No-op for a config that reads no box features and for an
// ensemble (its members write their own).
void write_cue_reference(const std::string& run_dir, const ExperimentConfig& config,
                         const std::vector<data::Drive>& drives, const std::vector<const data::Clip*>& train_clips);
// Throws toi::Error naming the file when it is missing ("retrain the run") or malformed.
baselines::CueReference read_cue_reference(const std::string& run_dir);

// The run's own (raw) scores of rows of box features, as score_run_clips_raw scores the objects
// those rows describe. Throws toi::Error with explain_unsupported's reason.
baselines::RowScorer run_row_scorer(const ExplainedRun& run);

// An image-free network on box features alone scoring rows as one-object clips of T frames
// (in eval mode, no grad). Exposed for the streaming estimator.
baselines::RowScorer network_row_scorer(model::ImportanceNet net, int64_t clip_length);

// One object's guidance ablation: its score and its scores with each factor off (named by
// `names`) -> the log-odds drops (bias + drops = logit(score)); `reason` the factor of the
// largest positive drop, "bottom_up" when no factor's removal lowers the score. Exposed for the
// streaming estimator.
baselines::CueAttribution guidance_attribution(double score, const std::vector<double>& without,
                                               const std::vector<std::string>& names, std::string& reason);
// guidance_name of each of the net's guidance factors.
std::vector<std::string> guidance_names(const model::ImportanceNet& net);

// The "box" feature rows of `clips` the run's models read, and each row's clip yaw rate.
struct ExplainedRows {
  baselines::FeatureTable table;
  std::vector<double> yaw_rate_deg_s;
};
ExplainedRows explained_rows(const ExplainedRun& run, const std::vector<data::Drive>& drives,
                             const std::vector<const data::Clip*>& clips);

// Attributions of every object of `clips` (`cache`: the prepared inputs of networks that read
// images). Throws toi::Error with explain_unsupported's reason.
RunExplanation explain_run_clips(const ExplainedRun& run, const std::vector<data::Drive>& drives,
                                 const std::vector<const data::Clip*>& clips,
                                 const prep::PreparedCache* cache = nullptr);

}  // namespace toi::run
