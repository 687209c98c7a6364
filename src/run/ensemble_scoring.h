#pragma once
// model.kind: ensemble, as a run folder holds it: the members (model.members: config files of any
// kind) are ordinary run folders RUN/members/<k>/, trained on the ensemble's data and eval
// sections and its train.seed (train/ensemble_run.h), and
//   RUN/ensemble.json  {"format": "toi-ensemble", "version": 1, "combine",
//                       "members": [{"dir": "members/1", "kind", "name", "quantiles": [1001]}]}
// Their scores are combined object by object (model.combine):
//   mean       the mean of the members' probabilities;
//   rank_mean  u = the mean of F_k(x_k), F_k the empirical CDF of member k's scores of its own
//              training objects (1001 quantiles kept), mapped back to a probability scale by
//              the mean of the members' quantile functions Q_k(u): scale-free like a rank mean,
//              yet an object is scored alone (streaming works) and eval.threshold keeps its
//              meaning.
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "config/experiment.h"
#include "data/types.h"
#include "eval/report.h"
#include "run/run_scoring.h"

namespace toi::run {

// Throws toi::Error when model.members is empty or model.combine is unknown.
void check_ensemble_config(const ExperimentConfig& config);

// The config member k (0-based) trains with: its file (with its own inherit chain), then the
// ensemble's data and eval sections (with eval.calibration none: the ensemble calibrates the
// combined score), train.seed, and train.init_from for network members. Throws toi::Error
// naming the ensemble's members when k is out of range or the file is missing.
ExperimentConfig member_config(const ExperimentConfig& ensemble, size_t k);

// ensemble.json's entry of member k: where, what, and the quantiles of its training scores.
nlohmann::json member_entry(const ExperimentConfig& member, size_t k, std::vector<double> training_scores);

// Writes RUN/ensemble.json atomically.
void write_ensemble(const std::string& run_dir, const ExperimentConfig& config, const nlohmann::json& members);

// The combined scores of `clips`, from the members saved in `run_dir`.
std::vector<eval::ScoredObject> score_ensemble(const ExperimentConfig& config, const std::string& run_dir,
                                               const std::vector<data::Drive>& drives,
                                               const std::vector<const data::Clip*>& clips,
                                               const RunScoringOptions& options);

// The members' training-score quantiles, as RUN/ensemble.json holds them (read and checked).
std::vector<std::vector<double>> ensemble_quantiles(const ExperimentConfig& config, const std::string& run_dir);

// One object's combined score from its members' scores of it (model.combine: mean | rank_mean).
double combine_member_scores(const std::string& how, const std::vector<double>& scores,
                             const std::vector<std::vector<double>>& quantiles);

// Exposed for tests: 1001 quantiles of `scores` (any order; not empty), the CDF they define
// (piecewise linear, 0 below the first and 1 above the last) and its inverse.
std::vector<double> score_quantiles(std::vector<double> scores);
double quantile_cdf(const std::vector<double>& quantiles, double x);
double quantile_inverse(const std::vector<double>& quantiles, double u);

}  // namespace toi::run
