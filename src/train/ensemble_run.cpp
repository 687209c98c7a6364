#include "train/ensemble_run.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "run/ensemble_scoring.h"
#include "run/run_folder.h"
#include "train/run_data.h"

namespace toi::train {
namespace {

// Trains member k (resumed when its folder holds trained state); false when a signal stopped it.
bool train_member(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks,
                  size_t k, TrainResult& result) {
  const ExperimentConfig member = run::member_config(config, k);
  TrainRequest r = request;
  r.run_dir = run::member_dir(request.run_dir, k);
  r.resume = run::has_trained_state(r.run_dir);
  spdlog::info("train: ensemble member {}/{} ({}, model.kind {}) -> {}", k + 1, config.model.members.size(),
               config.model.members[k], member.model.kind, r.run_dir);
  const TrainResult trained = run_training(member, r, hooks);
  result.steps += trained.steps;
  result.interrupted = trained.interrupted;
  result.signal = trained.signal;
  return !trained.interrupted;
}

// ensemble.json's member entries, each with the quantiles of its scores of the training clips.
nlohmann::json member_entries(const ExperimentConfig& config, const std::string& run_dir, const RunData& data) {
  const auto clips = pointers(data.train_clips);
  nlohmann::json members = nlohmann::json::array();
  for (size_t k = 0; k < config.model.members.size(); ++k) {
    const std::string dir = run::member_dir(run_dir, k);
    const ExperimentConfig member = load_config(dir + "/config.yaml");
    run::RunScoringOptions options;
    options.cache = data.cache.get();
    std::vector<double> scores;
    for (const auto& o : run::score_run_clips(member, dir, data.drives, clips, options)) scores.push_back(o.score);
    if (scores.empty()) throw Error(run_dir, 0, "ensemble: no training object to take the members' quantiles from");
    members.push_back(run::member_entry(member, k, std::move(scores)));
  }
  return members;
}

// Scores the test clips with the finished ensemble: its own scores (eval.calibration's map, when
// asked for, is fitted after training: train/score_calibration_fit.h).
std::vector<eval::ScoredObject> test_scores(const ExperimentConfig& config, const std::string& run_dir,
                                            const RunData& data) {
  run::RunScoringOptions options;
  options.cache = data.cache.get();
  return run::score_run_clips_uncalibrated(config, run_dir, data.drives, pointers(data.test_clips), options);
}

}  // namespace

TrainResult fit_ensemble(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks) {
  run::check_ensemble_config(config);
  const std::string config_yaml = to_yaml(config);
  check_run_folder(request.run_dir, config, config_yaml, request.resume);
  const auto start = std::chrono::steady_clock::now();
  make_dirs(request.run_dir);
  atomic_write(request.run_dir + "/config.yaml", config_yaml);
  TrainResult result;
  result.checkpoint = run::ensemble_path(request.run_dir);
  const bool trained = request.resume && file_exists(result.checkpoint);
  for (size_t k = 0; !trained && k < config.model.members.size(); ++k)
    if (!train_member(config, request, hooks, k, result)) return result;

  const std::string split = run::member_dir(request.run_dir, 0) + "/split.txt";
  RunData data = load_run_data(config, request.sources, split);
  if (!trained) {
    atomic_write(request.run_dir + "/split.txt", read_file(split));
    run::write_ensemble(request.run_dir, config, member_entries(config, request.run_dir, data));
  }
  const auto test = test_scores(config, request.run_dir, data);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.history.push_back(fitted_record(test, config.eval.threshold, seconds));
  atomic_write(request.run_dir + "/metrics.jsonl", epoch_json(result.history.back()) + "\n");
  return result;
}

}  // namespace toi::train
