#include "run/run_scoring.h"

#include <memory>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "eval/smoothing.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "run/backbone_cache.h"
#include "run/batch_builder.h"
#include "run/box_scoring.h"
#include "run/ensemble_scoring.h"
#include "run/int8_calibration.h"
#include "run/run_folder.h"
#include "run/scoring.h"

namespace toi::run {
namespace {

// The frozen-backbone map cache of a network that reads images. A frozen run's disk maps were
// made by these very backbones (the folder is keyed by their weights hash), so they are reused;
// otherwise maps live in memory for this scoring.
std::unique_ptr<BackboneMapCache> map_cache(const ExperimentConfig& config, const std::string& run_dir,
                                            model::ImportanceNet& net, const BatchBuilder& builder) {
  BackboneCacheOptions options;
  options.memory_mb = config.train.feature_cache_mb;
  if (config.train.backbone_mode == "frozen" && config.train.feature_cache == "disk")
    options.disk_dir = config.train.feature_cache_dir.empty() ? run_dir + "/backbone_maps"
                                                              : config.train.feature_cache_dir;
  return std::make_unique<BackboneMapCache>(net, builder, options);
}

}  // namespace

OpenedNetwork open_network(const ExperimentConfig& config, const std::string& run_dir,
                           const std::vector<data::Drive>& drives, const RunScoringOptions& options) {
  const std::string ckpt = checkpoint_path(run_dir);
  check_holds_no_other_kind(run_dir, config.model);
  if (!file_exists(ckpt)) throw Error(ckpt, 0, "no checkpoint: train the run first (`toi train --out RUN`)");
  OpenedNetwork out{model::ImportanceNet(config.model), std::make_unique<BatchBuilder>(config.model, drives, options.cache),
                    nullptr};
  model::load_checkpoint(ckpt, *out.net);
  install_backbone_precision(out.net, run_dir);  // int8 backbones when model.precision is int8
  out.net->eval();
  const InputNeeds needs = input_needs(out.net);
  if ((needs.frames || needs.semantic) && !options.cache)
    throw Error(run_dir, 0, "this model reads images; give --cache DIR (made by `toi prepare`)");
  if (needs.frames || needs.semantic) out.maps = map_cache(config, run_dir, out.net, *out.builder);
  return out;
}

ScoringOptions scoring_options(const ExperimentConfig& config, const RunScoringOptions& options) {
  ScoringOptions scoring;
  scoring.batch_size = config.train.batch_size;
  scoring.progress = options.progress;
  scoring.label = options.label;
  return scoring;
}

namespace {

// The paper's network (or a Table 2 network baseline) from RUN/checkpoint.pt.
std::vector<eval::ScoredObject> score_network(const ExperimentConfig& config, const std::string& run_dir,
                                              const std::vector<data::Drive>& drives,
                                              const std::vector<const data::Clip*>& clips,
                                              const RunScoringOptions& options) {
  OpenedNetwork opened = open_network(config, run_dir, drives, options);
  return score_clips(opened.net, *opened.builder, clips, opened.maps.get(), scoring_options(config, options));
}

}  // namespace

std::vector<eval::ScoredObject> score_run_clips_raw(const ExperimentConfig& config, const std::string& run_dir,
                                                    const std::vector<data::Drive>& drives,
                                                    const std::vector<const data::Clip*>& clips,
                                                    const RunScoringOptions& options) {
  if (is_ensemble(config.model)) return score_ensemble(config, run_dir, drives, clips, options);
  if (is_box_baseline(config.model)) return score_box_baseline(config, run_dir, drives, clips);
  return score_network(config, run_dir, drives, clips, options);
}

std::vector<eval::ScoredObject> score_run_clips_uncalibrated(const ExperimentConfig& config, const std::string& run_dir,
                                                             const std::vector<data::Drive>& drives,
                                                             const std::vector<const data::Clip*>& clips,
                                                             const RunScoringOptions& options) {
  auto objects = score_run_clips_raw(config, run_dir, drives, clips, options);
  eval::smooth_track_scores(objects, config.model.smooth);
  return objects;
}

std::vector<eval::ScoredObject> score_run_clips(const ExperimentConfig& config, const std::string& run_dir,
                                                const std::vector<data::Drive>& drives,
                                                const std::vector<const data::Clip*>& clips,
                                                const RunScoringOptions& options) {
  const auto calibration = open_calibration(config, run_dir);  // before scoring: a missing file fails fast
  auto objects = score_run_clips_uncalibrated(config, run_dir, drives, clips, options);
  calibrate_scores(objects, calibration);
  return objects;
}

std::optional<eval::ScoreCalibration> open_calibration(const ExperimentConfig& config, const std::string& run_dir) {
  const std::string& method = config.eval.calibration;
  if (method == "none") return std::nullopt;
  const std::string path = score_calibration_path(run_dir);
  if (!file_exists(path))
    throw Error(path, 0, "eval.calibration=" + method + " but the run has no score calibration: train it with "
                         "--set eval.calibration=" + method + ", or evaluate with --set eval.calibration=none");
  eval::ScoreCalibration calibration = eval::parse_calibration_json(read_file(path), path);
  if (calibration.method != method)
    throw Error(path, 0, "holds a " + calibration.method + " calibration, the config says eval.calibration=" + method);
  return calibration;
}

void calibrate_scores(std::vector<eval::ScoredObject>& objects,
                      const std::optional<eval::ScoreCalibration>& calibration) {
  if (!calibration) return;
  for (auto& o : objects) o.score = calibration->apply(o.score);
}

}  // namespace toi::run
