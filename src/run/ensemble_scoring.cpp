#include "run/ensemble_scoring.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/fs.h"
#include "run/run_folder.h"
#include "run/state_file.h"

namespace toi::run {
namespace {

constexpr const char* kEnsembleFormat = "toi-ensemble";
constexpr int kEnsembleVersion = 1;
constexpr int kQuantiles = 1001;

nlohmann::json read_ensemble(const std::string& run_dir, const ExperimentConfig& config) {
  const std::string path = ensemble_path(run_dir);
  nlohmann::json j = read_state_file(path, kEnsembleFormat, kEnsembleVersion, "ensemble");
  if (!j.contains("members") || !j["members"].is_array())
    throw Error(path, 0, std::string("expected a ") + kEnsembleFormat + " file of version " + std::to_string(kEnsembleVersion));
  if (j["members"].size() != config.model.members.size())
    throw Error(path, 0, "holds " + std::to_string(j["members"].size()) + " members, the config names " +
                             std::to_string(config.model.members.size()));
  return j;
}

std::vector<double> quantiles_of(const nlohmann::json& member, const std::string& path) {
  const auto q = member.value("quantiles", std::vector<double>{});
  if (q.size() != static_cast<size_t>(kQuantiles) || !std::is_sorted(q.begin(), q.end()))
    throw Error(path, 0, "a member's quantiles: expected " + std::to_string(kQuantiles) + " sorted values");
  return q;
}

}  // namespace

void check_ensemble_config(const ExperimentConfig& config) {
  if (config.model.members.empty())
    throw Error("model.kind=ensemble: model.members names no config (expected a list of config files)");
  if (config.model.combine != "mean" && config.model.combine != "rank_mean")
    throw Error("model.combine: expected mean or rank_mean, got '" + config.model.combine + "'");
}

ExperimentConfig member_config(const ExperimentConfig& ensemble, size_t k) {
  check_ensemble_config(ensemble);
  if (k >= ensemble.model.members.size())
    throw Error("ensemble: member " + std::to_string(k + 1) + " of " + std::to_string(ensemble.model.members.size()));
  const std::string& path = ensemble.model.members[k];
  if (!file_exists(path))
    throw Error(path, 0, "ensemble member " + std::to_string(k + 1) + " (model.members): no such config file");
  ExperimentConfig member = load_config(path);
  member.data = ensemble.data;
  member.eval = ensemble.eval;
  member.eval.calibration = "none";  // the members' scores are combined as they are; the ensemble's own
                                     // calibration (eval.calibration) maps the combination
  member.train.seed = ensemble.train.seed;
  if (!ensemble.train.init_from.empty() && !is_box_baseline(member.model) && !is_ensemble(member.model))
    member.train.init_from = ensemble.train.init_from;  // the network members start from it
  return member;
}

nlohmann::json member_entry(const ExperimentConfig& member, size_t k, std::vector<double> training_scores) {
  return {{"dir", "members/" + std::to_string(k + 1)},
          {"kind", member.model.kind},
          {"name", member.name},
          {"quantiles", score_quantiles(std::move(training_scores))}};
}

void write_ensemble(const std::string& run_dir, const ExperimentConfig& config, const nlohmann::json& members) {
  nlohmann::ordered_json j;
  j["format"] = kEnsembleFormat;
  j["version"] = kEnsembleVersion;
  j["combine"] = config.model.combine;
  j["members"] = members;
  atomic_write(ensemble_path(run_dir), j.dump() + "\n");
}

std::vector<eval::ScoredObject> score_ensemble(const ExperimentConfig& config, const std::string& run_dir,
                                               const std::vector<data::Drive>& drives,
                                               const std::vector<const data::Clip*>& clips,
                                               const RunScoringOptions& options) {
  const std::vector<std::vector<double>> quantiles = ensemble_quantiles(config, run_dir);
  std::vector<std::vector<eval::ScoredObject>> scored;
  for (size_t k = 0; k < quantiles.size(); ++k) {
    const std::string dir = member_dir(run_dir, k);
    scored.push_back(score_run_clips(load_config(dir + "/config.yaml"), dir, drives, clips, options));
  }
  std::vector<eval::ScoredObject> out = scored.front();
  std::vector<double> member_scores(scored.size());
  for (size_t i = 0; i < out.size(); ++i) {
    for (size_t k = 0; k < scored.size(); ++k) member_scores[k] = scored[k][i].score;
    out[i].score = combine_member_scores(config.model.combine, member_scores, quantiles);
  }
  return out;
}

std::vector<std::vector<double>> ensemble_quantiles(const ExperimentConfig& config, const std::string& run_dir) {
  check_ensemble_config(config);
  const nlohmann::json j = read_ensemble(run_dir, config);
  std::vector<std::vector<double>> quantiles;
  for (const auto& member : j["members"]) quantiles.push_back(quantiles_of(member, ensemble_path(run_dir)));
  return quantiles;
}

double combine_member_scores(const std::string& how, const std::vector<double>& scores,
                             const std::vector<std::vector<double>>& quantiles) {
  const double n = static_cast<double>(scores.size());
  double sum = 0;
  for (size_t k = 0; k < scores.size(); ++k) sum += how == "mean" ? scores[k] : quantile_cdf(quantiles[k], scores[k]);
  if (how == "mean") return sum / n;
  double back = 0;
  for (const auto& q : quantiles) back += quantile_inverse(q, sum / n);
  return back / n;
}

std::vector<double> score_quantiles(std::vector<double> scores) {
  if (scores.empty()) throw Error("score_quantiles: no score");
  std::sort(scores.begin(), scores.end());
  std::vector<double> q(kQuantiles);
  const double last = static_cast<double>(scores.size() - 1);
  for (int i = 0; i < kQuantiles; ++i) {
    const double p = last * i / (kQuantiles - 1);
    const size_t lo = static_cast<size_t>(std::floor(p));
    const size_t hi = std::min(lo + 1, scores.size() - 1);
    q[static_cast<size_t>(i)] = scores[lo] + (p - static_cast<double>(lo)) * (scores[hi] - scores[lo]);
  }
  return q;
}

double quantile_cdf(const std::vector<double>& q, double x) {
  const double steps = static_cast<double>(q.size() - 1);
  const auto lo = std::lower_bound(q.begin(), q.end(), x);
  const auto hi = std::upper_bound(q.begin(), q.end(), x);
  if (hi == q.begin()) return 0.0;
  if (lo == q.end()) return 1.0;
  if (lo != hi) return 0.5 * static_cast<double>((lo - q.begin()) + (hi - q.begin()) - 1) / steps;
  const size_t i = static_cast<size_t>(hi - q.begin()) - 1;  // q[i] < x < q[i + 1]
  return (static_cast<double>(i) + (x - q[i]) / (q[i + 1] - q[i])) / steps;
}

double quantile_inverse(const std::vector<double>& q, double u) {
  const double p = std::clamp(u, 0.0, 1.0) * static_cast<double>(q.size() - 1);
  const size_t i = std::min(static_cast<size_t>(std::floor(p)), q.size() - 1);
  const size_t j = std::min(i + 1, q.size() - 1);
  return q[i] + (p - static_cast<double>(i)) * (q[j] - q[i]);
}

}  // namespace toi::run
