#include "run/box_scoring.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <map>

#include "baselines/features.h"
#include "core/error.h"
#include "core/fs.h"
#include "prep/saliency.h"
#include "run/run_folder.h"
#include "run/state_file.h"

namespace toi::run {
namespace {

constexpr const char* kBoxFormat = "toi-box-model";
constexpr int kBoxVersion = 1;

std::vector<eval::ScoredObject> scored(const std::vector<const data::Clip*>& clips,
                                       const std::vector<double>& scores) {
  std::vector<eval::ScoredObject> out;
  out.reserve(scores.size());
  for (const data::Clip* c : clips)
    for (const auto& o : c->objects) out.push_back({c->drive_id, c->end_frame, o.obj_id, o.label, scores.at(out.size())});
  return out;
}

// The saliency row: the mean model.saliency_method saliency inside each object's box at the
// clip's last frame, on the drive's original frame (needs the frames: --raw).
std::vector<double> saliency_scores(const ExperimentConfig& config, const std::vector<data::Drive>& drives,
                                    const std::vector<const data::Clip*>& clips) {
  std::map<std::string, const data::Drive*> by_id;
  for (const auto& d : drives) by_id[d.id] = &d;
  std::vector<double> out;
  for (const data::Clip* c : clips) {
    const data::Drive* d = by_id.at(c->drive_id);
    if (d->raw_dir.empty())
      throw Error("model.kind=saliency scores the frames: give the drives' images (--raw), drive " + d->id +
                  " has none");
    std::vector<data::Box> boxes;
    for (const auto& o : c->objects) boxes.push_back(o.boxes.back());
    for (double s : prep::box_saliency(d->image_path(c->end_frame), boxes, config.model.saliency_method))
      out.push_back(s);
  }
  return out;
}

nlohmann::json read_json(const std::string& path, const model::ModelConfig& config) {
  nlohmann::json j = read_state_file(path, kBoxFormat, kBoxVersion, "baseline model");
  const std::string kind = j.value("kind", "");
  if (kind != config.kind)
    throw Error(path, 0, "the run holds a model of kind '" + kind + "', but the config says model.kind=" + config.kind);
  return j;
}

}  // namespace

std::string feature_set_of(const baselines::BoxModel* model, const ExperimentConfig& config) {
  return model ? model->feature_set() : "saliency:" + config.model.saliency_method;
}

std::function<baselines::FrameSize(const std::string&)> frame_sizes(const std::vector<data::Drive>& drives) {
  std::map<std::string, baselines::FrameSize> sizes;
  for (const auto& d : drives) sizes[d.id] = {d.image_width, d.image_height};
  return [sizes](const std::string& id) {
    auto it = sizes.find(id);
    if (it == sizes.end()) throw Error("baselines: a clip of drive " + id + " that was not loaded");
    return it->second;
  };
}

baselines::BaselineConfig learner_config(const ExperimentConfig& config) {
  baselines::BaselineConfig c = config.baseline;
  c.seed = config.train.seed;  // one seed per run, as for the network
  c.threads = config.train.threads;
  return c;
}

std::unique_ptr<baselines::BoxModel> make_learner(const ExperimentConfig& config) {
  if (config.model.kind == "saliency") return nullptr;
  return baselines::make_box_model(config.model.kind, learner_config(config));
}

baselines::FeatureTable feature_table(const baselines::BoxModel& model, const ExperimentConfig& config,
                                      const std::vector<data::Drive>& drives,
                                      const std::vector<const data::Clip*>& clips) {
  return baselines::feature_table(clips, frame_sizes(drives), model.feature_set(), learner_config(config));
}

std::vector<eval::ScoredObject> score_with(const baselines::BoxModel* model, const ExperimentConfig& config,
                                           const std::vector<data::Drive>& drives,
                                           const std::vector<const data::Clip*>& clips) {
  if (!model) return scored(clips, saliency_scores(config, drives, clips));
  return scored(clips, model->score(feature_table(*model, config, drives, clips)));
}

void write_box_model(const std::string& run_dir, const ExperimentConfig& config, const baselines::BoxModel* model) {
  nlohmann::ordered_json j;
  j["format"] = kBoxFormat;
  j["version"] = kBoxVersion;
  j["kind"] = config.model.kind;
  j["feature_set"] = feature_set_of(model, config);
  j["config"] = to_yaml(config);
  j["state"] = model ? model->save() : nlohmann::json{{"method", config.model.saliency_method}};
  atomic_write(box_model_path(run_dir), j.dump() + "\n");
}

std::unique_ptr<baselines::BoxModel> read_box_model(const std::string& run_dir, const ExperimentConfig& config) {
  const nlohmann::json j = read_json(box_model_path(run_dir), config.model);
  auto model = make_learner(config);
  if (model) model->load(j.at("state"));
  return model;
}

std::vector<eval::ScoredObject> score_box_baseline(const ExperimentConfig& config, const std::string& run_dir,
                                                   const std::vector<data::Drive>& drives,
                                                   const std::vector<const data::Clip*>& clips) {
  auto model = read_box_model(run_dir, config);
  return score_with(model.get(), config, drives, clips);
}

}  // namespace toi::run
