#include "train/ensemble_run.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "train/baseline_run.h"
#include "train/run_data.h"

namespace toi::train {
namespace {

constexpr const char* kFormat = "toi-ensemble";
constexpr int kVersion = 1;
constexpr int kQuantiles = 1001;

std::string member_dir(const std::string& run_dir, size_t k) {
  return run_dir + "/members/" + std::to_string(k + 1);
}

void check_ensemble_config(const ExperimentConfig& config) {
  if (config.model.members.empty())
    throw Error("model.kind=ensemble: model.members names no config (expected a list of config files)");
  if (config.model.combine != "mean" && config.model.combine != "rank_mean")
    throw Error("model.combine: expected mean or rank_mean, got '" + config.model.combine + "'");
}

void check_run_folder(const std::string& run_dir, const std::string& config_yaml, bool resume) {
  if (run_dir.empty()) throw Error("train: a run folder (--out) is required");
  for (const std::string& other : {checkpoint_path(run_dir), box_model_path(run_dir)})
    if (file_exists(other)) throw Error(other, 0, "the run folder holds another model than an ensemble");
  const std::string path = ensemble_path(run_dir);
  if (!resume && file_exists(path))
    throw Error(path, 0, "the run folder already holds an ensemble: pass --resume to reuse it, or choose another --out");
  if (resume && file_exists(run_dir + "/config.yaml") && read_file(run_dir + "/config.yaml") != config_yaml)
    throw Error(run_dir + "/config.yaml", 0, "--resume: the config differs from the run's config.yaml");
}

nlohmann::json read_ensemble(const std::string& run_dir, const ExperimentConfig& config) {
  const std::string path = ensemble_path(run_dir);
  if (!file_exists(path)) throw Error(path, 0, "no ensemble: train the run first (`toi train --out RUN`)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, 0, std::string("not an ensemble file (expected JSON): ") + e.what());
  }
  if (!j.is_object() || j.value("format", "") != kFormat || j.value("version", 0) != kVersion ||
      !j.contains("members") || !j["members"].is_array())
    throw Error(path, 0, std::string("expected a ") + kFormat + " file of version " + std::to_string(kVersion));
  if (j["members"].size() != config.model.members.size())
    throw Error(path, 0, "holds " + std::to_string(j["members"].size()) + " members, the config names " +
                             std::to_string(config.model.members.size()));
  return j;
}

// Trains member k (resumed when its folder holds trained state); false when a signal stopped it.
bool train_member(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks,
                  size_t k, TrainResult& result) {
  const ExperimentConfig member = member_config(config, k);
  TrainRequest r = request;
  r.run_dir = member_dir(request.run_dir, k);
  r.resume = has_trained_state(r.run_dir);
  spdlog::info("train: ensemble member {}/{} ({}, model.kind {}) -> {}", k + 1, config.model.members.size(),
               config.model.members[k], member.model.kind, r.run_dir);
  const TrainResult trained = run_training(member, r, hooks);
  result.steps += trained.steps;
  result.interrupted = trained.interrupted;
  result.signal = trained.signal;
  return !trained.interrupted;
}

// ensemble.json's member entries: where, what, and the quantiles of its training scores.
nlohmann::json member_entries(const ExperimentConfig& config, const std::string& run_dir, const RunData& data) {
  const auto clips = pointers(data.train_clips);
  nlohmann::json members = nlohmann::json::array();
  for (size_t k = 0; k < config.model.members.size(); ++k) {
    const std::string dir = member_dir(run_dir, k);
    const ExperimentConfig member = load_config(dir + "/config.yaml");
    RunScoringOptions options;
    options.cache = data.cache.get();
    std::vector<double> scores;
    for (const auto& o : score_run_clips(member, dir, data.drives, clips, options)) scores.push_back(o.score);
    if (scores.empty()) throw Error(run_dir, 0, "ensemble: no training object to take the members' quantiles from");
    members.push_back({{"dir", "members/" + std::to_string(k + 1)},
                       {"kind", member.model.kind},
                       {"name", member.name},
                       {"quantiles", score_quantiles(std::move(scores))}});
  }
  return members;
}

std::vector<double> quantiles_of(const nlohmann::json& member, const std::string& path) {
  const auto q = member.value("quantiles", std::vector<double>{});
  if (q.size() != static_cast<size_t>(kQuantiles) || !std::is_sorted(q.begin(), q.end()))
    throw Error(path, 0, "a member's quantiles: expected " + std::to_string(kQuantiles) + " sorted values");
  return q;
}

}  // namespace

bool is_ensemble(const model::ModelConfig& config) { return config.kind == "ensemble"; }

std::string ensemble_path(const std::string& run_dir) { return run_dir + "/ensemble.json"; }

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
  member.train.seed = ensemble.train.seed;
  return member;
}

TrainResult fit_ensemble(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks) {
  check_ensemble_config(config);
  if (request.world.distributed())
    throw Error("train: an ensemble trains its members one after another in one process; train a "
                "network member data-parallel on its own (`toi train --config MEMBER --nproc N`)");
  const std::string config_yaml = to_yaml(config);
  check_run_folder(request.run_dir, config_yaml, request.resume);
  const auto start = std::chrono::steady_clock::now();
  make_dirs(request.run_dir);
  atomic_write(request.run_dir + "/config.yaml", config_yaml);
  TrainResult result;
  result.checkpoint = ensemble_path(request.run_dir);
  const bool trained = request.resume && file_exists(result.checkpoint);
  for (size_t k = 0; !trained && k < config.model.members.size(); ++k)
    if (!train_member(config, request, hooks, k, result)) return result;

  const std::string split = member_dir(request.run_dir, 0) + "/split.txt";
  RunData data = load_run_data(config, request.sources, split);
  if (!trained) {
    atomic_write(request.run_dir + "/split.txt", read_file(split));
    nlohmann::ordered_json j;
    j["format"] = kFormat;
    j["version"] = kVersion;
    j["combine"] = config.model.combine;
    j["members"] = member_entries(config, request.run_dir, data);
    atomic_write(result.checkpoint, j.dump() + "\n");
  }
  RunScoringOptions options;
  options.cache = data.cache.get();
  const auto test_clips = pointers(data.test_clips);
  const auto test = score_run_clips(config, request.run_dir, data.drives, test_clips, options);
  EpochRecord record;
  record.epoch = 1;
  record.evaluated = !test.empty();
  if (record.evaluated) record.test = eval::evaluate(test, config.eval.threshold).overall;
  record.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.history.push_back(record);
  atomic_write(request.run_dir + "/metrics.jsonl", epoch_json(record) + "\n");
  return result;
}

std::vector<eval::ScoredObject> score_ensemble(const ExperimentConfig& config, const std::string& run_dir,
                                               const std::vector<data::Drive>& drives,
                                               const std::vector<const data::Clip*>& clips,
                                               const RunScoringOptions& options) {
  check_ensemble_config(config);
  const nlohmann::json j = read_ensemble(run_dir, config);
  std::vector<std::vector<eval::ScoredObject>> scored;
  std::vector<std::vector<double>> quantiles;
  for (size_t k = 0; k < j["members"].size(); ++k) {
    const std::string dir = member_dir(run_dir, k);
    scored.push_back(score_run_clips(load_config(dir + "/config.yaml"), dir, drives, clips, options));
    quantiles.push_back(quantiles_of(j["members"][k], ensemble_path(run_dir)));
  }
  std::vector<eval::ScoredObject> out = scored.front();
  const double n = static_cast<double>(scored.size());
  for (size_t i = 0; i < out.size(); ++i) {
    double sum = 0;
    for (size_t k = 0; k < scored.size(); ++k)
      sum += config.model.combine == "mean" ? scored[k][i].score : quantile_cdf(quantiles[k], scored[k][i].score);
    if (config.model.combine == "mean") {
      out[i].score = sum / n;
    } else {
      double back = 0;
      for (const auto& q : quantiles) back += quantile_inverse(q, sum / n);
      out[i].score = back / n;
    }
  }
  return out;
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

}  // namespace toi::train
