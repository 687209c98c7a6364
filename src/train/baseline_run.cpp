#include "train/baseline_run.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "core/error.h"
#include "core/fs.h"
#include "data/split.h"
#include "run/box_scoring.h"
#include "run/explain.h"
#include "run/run_folder.h"
#include "train/run_data.h"

namespace toi::train {
namespace {

// A new fit: the run's config and split, then the learner on the training clips' features.
std::unique_ptr<baselines::BoxModel> fit_learner(const ExperimentConfig& config, const std::string& config_yaml,
                                                 const TrainRequest& request, const RunData& data) {
  atomic_write(request.run_dir + "/config.yaml", config_yaml);
  data::write_split(data.split, request.run_dir + "/split.txt",
                    "split of run " + config.name + " (data.split=" + config.data.split + ")");
  auto model = run::make_learner(config);
  const auto train_clips = pointers(data.train_clips);
  if (model && model->needs_fit()) {
    if (train_clips.empty()) throw Error(request.sources.annotations_dir, 0, "no training clip has an object");
    model->fit(run::feature_table(*model, config, data.drives, train_clips));
  }
  run::write_box_model(request.run_dir, config, model.get());
  if (model) run::write_cue_reference(request.run_dir, config, data.drives, train_clips);
  return model;
}

}  // namespace

TrainResult fit_box_baseline(const ExperimentConfig& config, const TrainRequest& request,
                             const TrainHooks& hooks) {
  if (!config.train.init_from.empty())
    throw Error("train.init_from: a box-level baseline (model.kind " + config.model.kind +
                ") has no network weights to start from; only network runs take it");
  const std::string config_yaml = to_yaml(config);
  check_run_folder(request.run_dir, config, config_yaml, request.resume);
  const bool reuse = request.resume && file_exists(run::box_model_path(request.run_dir));
  const auto start = std::chrono::steady_clock::now();
  make_dirs(request.run_dir);

  RunData data = load_run_data(config, request.sources, reuse ? request.run_dir + "/split.txt" : "");
  auto model = reuse ? run::read_box_model(request.run_dir, config) : fit_learner(config, config_yaml, request, data);
  spdlog::info("train: baseline {} ({}) fitted on {} training clips of {}", config.model.kind,
               run::feature_set_of(model.get(), config), data.train_clips.size(), drives_text(data.drives));

  const auto test = run::score_with(model.get(), config, data.drives, pointers(data.test_clips));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  TrainResult result;
  result.history.push_back(fitted_record(test, config.eval.threshold, seconds));
  result.checkpoint = run::box_model_path(request.run_dir);
  atomic_write(request.run_dir + "/metrics.jsonl", epoch_json(result.history.back()) + "\n");
  (void)hooks;
  return result;
}

}  // namespace toi::train
