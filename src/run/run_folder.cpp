#include "run/run_folder.h"

#include "core/error.h"
#include "core/fs.h"

namespace toi::run {
namespace {

// What a state file holds, for messages.
std::string kind_of_file(const std::string& run_dir, const std::string& path) {
  if (path == checkpoint_path(run_dir)) return "a network checkpoint";
  if (path == box_model_path(run_dir)) return "a box-level baseline";
  return "an ensemble";
}

}  // namespace

std::string checkpoint_path(const std::string& run_dir) { return run_dir + "/checkpoint.pt"; }
std::string box_model_path(const std::string& run_dir) { return run_dir + "/model.json"; }
std::string ensemble_path(const std::string& run_dir) { return run_dir + "/ensemble.json"; }
std::string score_calibration_path(const std::string& run_dir) { return run_dir + "/score_calibration.json"; }

std::string member_dir(const std::string& run_dir, size_t k) {
  return run_dir + "/members/" + std::to_string(k + 1);
}

bool is_box_baseline(const model::ModelConfig& config) {
  const std::string& k = config.kind;
  return k == "heuristic" || k == "logreg" || k == "mlp" || k == "xgboost" || k == "ohnbar" || k == "saliency";
}

bool is_ensemble(const model::ModelConfig& config) { return config.kind == "ensemble"; }

bool is_clip_scored(const model::ModelConfig& config) { return is_box_baseline(config) || is_ensemble(config); }

std::string trained_state_path(const std::string& run_dir, const model::ModelConfig& config) {
  return is_ensemble(config) ? ensemble_path(run_dir) : is_box_baseline(config) ? box_model_path(run_dir)
                                                                                : checkpoint_path(run_dir);
}

bool has_trained_state(const std::string& run_dir) {
  return file_exists(checkpoint_path(run_dir)) || file_exists(box_model_path(run_dir)) ||
         file_exists(ensemble_path(run_dir));
}

void check_holds_no_other_kind(const std::string& run_dir, const model::ModelConfig& config) {
  const std::string own = trained_state_path(run_dir, config);
  for (const std::string& other : {checkpoint_path(run_dir), box_model_path(run_dir), ensemble_path(run_dir)})
    if (other != own && file_exists(other))
      throw Error(other, 0, "the run folder holds " + kind_of_file(run_dir, other) + ", but the config says model.kind=" +
                                config.kind + " (" + kind_of_file(run_dir, own) + "): choose another --out");
}

}  // namespace toi::run
