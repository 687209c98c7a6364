#include "train/baseline_run.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>

#include "baselines/box_model.h"
#include "baselines/features.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/split.h"
#include "prep/saliency.h"
#include "train/ensemble_run.h"
#include "train/run_data.h"

namespace toi::train {
namespace {

constexpr const char* kFormat = "toi-box-model";
constexpr int kVersion = 1;

std::function<baselines::FrameSize(const std::string&)> frame_sizes(
    const std::vector<data::Drive>& drives) {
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
  c.seed = config.train.seed;       // one seed per run, as for the network
  c.threads = config.train.threads;
  return c;
}

std::vector<eval::ScoredObject> scored(const std::vector<const data::Clip*>& clips,
                                       const std::vector<double>& scores) {
  std::vector<eval::ScoredObject> out;
  out.reserve(scores.size());
  for (const data::Clip* c : clips)
    for (const auto& o : c->objects)
      out.push_back({c->drive_id, c->end_frame, o.obj_id, o.label, scores.at(out.size())});
  return out;
}

nlohmann::json read_box_model(const std::string& path, const model::ModelConfig& config) {
  if (!file_exists(path))
    throw Error(path, 0, "no baseline model: train the run first (`toi train --out RUN`)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, 0, std::string("not a baseline model file (expected JSON): ") + e.what());
  }
  if (!j.is_object() || j.value("format", "") != kFormat || j.value("version", 0) != kVersion)
    throw Error(path, 0, std::string("expected a ") + kFormat + " file of version " +
                             std::to_string(kVersion));
  const std::string kind = j.value("kind", "");
  if (kind != config.kind)
    throw Error(path, 0, "the run holds a model of kind '" + kind +
                             "', but the config says model.kind=" + config.kind);
  return j;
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

std::vector<double> score_with(const baselines::BoxModel* model, const ExperimentConfig& config,
                               const std::vector<data::Drive>& drives,
                               const std::vector<const data::Clip*>& clips) {
  if (!model) return saliency_scores(config, drives, clips);
  const auto table = baselines::feature_table(clips, frame_sizes(drives), model->feature_set(),
                                              learner_config(config));
  return model->score(table);
}

EpochRecord test_record(const std::vector<eval::ScoredObject>& test, double threshold,
                        double seconds) {
  EpochRecord r;
  r.epoch = 1;
  r.seconds = seconds;
  r.evaluated = !test.empty();
  if (r.evaluated) r.test = eval::evaluate(test, threshold).overall;
  return r;
}

void check_run_folder(const std::string& run_dir, const std::string& config_yaml, bool resume) {
  if (run_dir.empty()) throw Error("train: a run folder (--out) is required");
  const std::string path = box_model_path(run_dir);
  if (file_exists(checkpoint_path(run_dir)))
    throw Error(checkpoint_path(run_dir), 0,
                "the run folder holds a network checkpoint, not a box-level baseline");
  if (file_exists(ensemble_path(run_dir)))
    throw Error(ensemble_path(run_dir), 0, "the run folder holds an ensemble, not a box-level baseline");
  if (!resume && file_exists(path))
    throw Error(path, 0,
                "the run folder already holds a baseline model: pass --resume to reuse it, or "
                "choose another --out");
  if (resume && file_exists(path) && read_file(run_dir + "/config.yaml") != config_yaml)
    throw Error(path, 0, "--resume: the config differs from the run's config.yaml");
}

}  // namespace

bool is_box_baseline(const model::ModelConfig& config) {
  const std::string& k = config.kind;
  return k == "heuristic" || k == "logreg" || k == "mlp" || k == "xgboost" || k == "ohnbar" || k == "saliency";
}

namespace {
// The learner of a box-level kind; nullptr for the training-free saliency row (scored from the
// frames, train/baseline_run.cpp saliency_scores).
std::unique_ptr<baselines::BoxModel> make_learner(const ExperimentConfig& config) {
  if (config.model.kind == "saliency") return nullptr;
  return baselines::make_box_model(config.model.kind, learner_config(config));
}
std::string feature_set_of(const baselines::BoxModel* model, const ExperimentConfig& config) {
  return model ? model->feature_set() : "saliency:" + config.model.saliency_method;
}
}  // namespace

std::string box_model_path(const std::string& run_dir) { return run_dir + "/model.json"; }

TrainResult fit_box_baseline(const ExperimentConfig& config, const TrainRequest& request,
                             const TrainHooks& hooks) {
  const std::string config_yaml = to_yaml(config);
  check_run_folder(request.run_dir, config_yaml, request.resume);
  const std::string path = box_model_path(request.run_dir);
  const std::string split_path = request.run_dir + "/split.txt";
  const bool reuse = request.resume && file_exists(path);
  const auto start = std::chrono::steady_clock::now();
  make_dirs(request.run_dir);

  RunData data = load_run_data(config, request.sources, reuse ? split_path : "");
  auto model = make_learner(config);
  const auto train_clips = pointers(data.train_clips);
  if (reuse) {
    const nlohmann::json state = read_box_model(path, config.model).at("state");
    if (model) model->load(state);
  } else {
    atomic_write(request.run_dir + "/config.yaml", config_yaml);
    data::write_split(data.split, split_path,
                      "split of run " + config.name + " (data.split=" + config.data.split + ")");
    if (model && model->needs_fit()) {
      if (train_clips.empty())
        throw Error(request.sources.annotations_dir, 0, "no training clip has an object");
      model->fit(baselines::feature_table(train_clips, frame_sizes(data.drives),
                                          model->feature_set(), learner_config(config)));
    }
    nlohmann::ordered_json j;
    j["format"] = kFormat;
    j["version"] = kVersion;
    j["kind"] = config.model.kind;
    j["feature_set"] = feature_set_of(model.get(), config);
    j["config"] = config_yaml;
    j["state"] = model ? model->save() : nlohmann::json{{"method", config.model.saliency_method}};
    atomic_write(path, j.dump() + "\n");
  }
  spdlog::info("train: baseline {} ({}) fitted on {} training clips of {} drives", config.model.kind,
               feature_set_of(model.get(), config), train_clips.size(), data.drives.size());

  const auto test_clips = pointers(data.test_clips);
  const auto test = scored(test_clips, score_with(model.get(), config, data.drives, test_clips));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  TrainResult result;
  result.history.push_back(test_record(test, config.eval.threshold, seconds));
  result.checkpoint = path;
  atomic_write(request.run_dir + "/metrics.jsonl", epoch_json(result.history.back()) + "\n");
  (void)hooks;
  return result;
}

std::vector<eval::ScoredObject> score_box_baseline(const ExperimentConfig& config,
                                                   const std::string& run_dir,
                                                   const std::vector<data::Drive>& drives,
                                                   const std::vector<const data::Clip*>& clips) {
  const nlohmann::json j = read_box_model(box_model_path(run_dir), config.model);
  auto model = make_learner(config);
  if (model) model->load(j.at("state"));
  return scored(clips, score_with(model.get(), config, drives, clips));
}

}  // namespace toi::train
