#pragma once
// model.kind: ensemble. The members (model.members: config files of any kind: the network,
// XGBoost, logistic regression, the MLP, another ensemble ...) are each trained by their own
// trainer into RUN/members/<k>/, an ordinary run folder, on the ensemble's data and eval sections
// and its train.seed, so that one split, one cross-validation fold and one training seed hold for
// all of them. Their scores are combined object by object (model.combine):
//   mean       the mean of the members' probabilities;
//   rank_mean  u = the mean of F_k(x_k), F_k the empirical CDF of member k's scores of its own
//              training objects (1001 quantiles kept), mapped back to a probability scale by
//              the mean of the members' quantile functions Q_k(u): scale-free like a rank mean,
//              yet an object is scored alone (streaming works) and eval.threshold keeps its
//              meaning.
// The run folder holds RUN/config.yaml, RUN/split.txt (member 1's), RUN/metrics.jsonl (one line:
// the test metrics) and
//   RUN/ensemble.json  {"format": "toi-ensemble", "version": 1, "combine",
//                       "members": [{"dir": "members/1", "kind", "name", "quantiles": [1001]}]}
// written atomically last, so an interrupted training resumes member by member.
#include <string>
#include <vector>

#include "config/experiment.h"
#include "data/types.h"
#include "eval/report.h"
#include "train/run_scoring.h"
#include "train/trainer.h"

namespace toi::train {

bool is_ensemble(const model::ModelConfig& config);

// RUN/ensemble.json.
std::string ensemble_path(const std::string& run_dir);

// The config member k (0-based) trains with: its file (with its own inherit chain), then the
// ensemble's data and eval sections and train.seed. Throws toi::Error naming the ensemble's
// members when k is out of range or the file is missing.
ExperimentConfig member_config(const ExperimentConfig& ensemble, size_t k);

// Trains every member (resuming those already trained with request.resume), then writes
// RUN/ensemble.json and scores the test clips.
TrainResult fit_ensemble(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks);

// The combined scores of `clips`, from the members saved in `run_dir`.
std::vector<eval::ScoredObject> score_ensemble(const ExperimentConfig& config, const std::string& run_dir,
                                               const std::vector<data::Drive>& drives,
                                               const std::vector<const data::Clip*>& clips,
                                               const RunScoringOptions& options);

// Exposed for tests: 1001 quantiles of `scores` (any order; not empty), the CDF they define
// (piecewise linear, 0 below the first and 1 above the last) and its inverse.
std::vector<double> score_quantiles(std::vector<double> scores);
double quantile_cdf(const std::vector<double>& quantiles, double x);
double quantile_inverse(const std::vector<double>& quantiles, double u);

}  // namespace toi::train
