#include "train/score_calibration_fit.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "core/error.h"
#include "core/fs.h"
#include "data/dataset.h"
#include "data/split.h"
#include "eval/score_calibration.h"
#include "run/run_folder.h"
#include "train/cross_validation.h"

namespace toi::train {
namespace {

// The scored drives the run trained on: those of RUN/split.txt's training side (every drive, for
// a random frame split) that --annotations holds; data.sources' drives stay in every fold's
// training, as in any `toi cv`.
std::vector<data::Drive> training_drives(const std::string& run_dir, const ExperimentConfig& config,
                                         const DataSources& sources) {
  const std::vector<std::string> train = drives_of(data::read_split(run_dir + "/split.txt").train);  // sorted
  std::vector<data::Drive> out;
  for (auto& d : data::load_drives(sources.annotations_dir, sources.raw_dir, config.data))
    if (std::binary_search(train.begin(), train.end(), d.id)) out.push_back(std::move(d));
  return out;
}

// eval.calibration_folds, capped by the training drives with an important object (a fold
// without one has no AP, and make_folds refuses it).
int fold_count(const std::vector<data::Drive>& drives, const ExperimentConfig& config, const DataSources& sources) {
  const int asked = config.eval.calibration_folds;
  if (asked < 2) throw Error("eval.calibration_folds: expected at least 2, got " + std::to_string(asked));
  int with_positive = 0;
  for (const auto& d : drives)
    with_positive += std::any_of(d.rows.begin(), d.rows.end(), [](const data::AnnotationRow& r) { return r.label; });
  if (with_positive < 2)
    throw Error(sources.annotations_dir, 0,
                "eval.calibration=" + config.eval.calibration + ": " + std::to_string(with_positive) +
                    " training drive(s) with an important object; out-of-fold scores need at least 2 "
                    "(or set eval.calibration=none)");
  if (with_positive < asked)
    spdlog::warn("calibration: {} folds asked (eval.calibration_folds), {} training drives have an important "
                 "object: {} folds", asked, with_positive, with_positive);
  return std::min(asked, with_positive);
}

}  // namespace

ExperimentConfig calibration_cv_config(const ExperimentConfig& config, const std::vector<std::string>& drives) {
  ExperimentConfig c = config;
  c.data.drives = drives;
  c.eval.calibration = "none";
  c.eval.reasons = false;
  c.eval.pr_curve = false;
  c.eval.bootstrap = 0;
  return c;
}

void fit_score_calibration(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks) {
  if (config.eval.calibration == "none") return;
  const std::string path = run::score_calibration_path(request.run_dir);
  if (request.resume && file_exists(path)) return;
  const std::vector<data::Drive> drives = training_drives(request.run_dir, config, request.sources);
  std::vector<std::string> ids;
  for (const auto& d : drives) ids.push_back(d.id);
  const ExperimentConfig cv_config = calibration_cv_config(config, ids);
  CvRequest cv;
  cv.sources = request.sources;
  cv.folds = fold_count(drives, config, request.sources);
  cv.out_dir = request.run_dir + "/calibration";
  cv.config_label = config.name + " (out-of-fold scores for eval.calibration)";
  cv.hooks = hooks;
  spdlog::info("calibration: {} by-drive folds over the {} training drives -> {}", cv.folds, drives.size(),
               cv.out_dir);
  run_cross_validation(cv_config, cv);

  const auto objects = read_cv_scores(cv.out_dir);
  const std::vector<double> scores = eval::scores_of(objects);
  const std::vector<int> labels = eval::labels_of(objects);
  const eval::ScoreCalibration calibration = eval::fit_calibration(config.eval.calibration, scores, labels);
  std::vector<double> mapped;
  for (double s : scores) mapped.push_back(calibration.apply(s));
  atomic_write(path, eval::calibration_json(calibration));
  spdlog::info("calibration: {} fitted on {} out-of-fold scores ({} important): ECE {} -> {} on them; {}",
               calibration.method, scores.size(), calibration.positives,
               eval::format_percent(eval::expected_calibration_error(scores, labels)),
               eval::format_percent(eval::expected_calibration_error(mapped, labels)), path);
}

}  // namespace toi::train
