#include "run/int8_calibration.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "run/backbone_cache.h"
#include "run/state_file.h"

namespace toi::run {
namespace {

constexpr const char* kFormat = "toi-int8-calibration";
constexpr int kVersion = 1;
constexpr size_t kBatch = 16;  // images per fp32 backbone call while recording

constexpr model::BackboneKind kKinds[] = {model::BackboneKind::kFrame, model::BackboneKind::kFlow,
                                          model::BackboneKind::kSemantic};

// Ranges of one backbone over the images of `frames`, kBatch images a call.
model::BackboneRanges ranges_of(model::ImportanceNet& net, model::BackboneKind kind, const BatchBuilder& builder,
                                const std::vector<std::pair<std::string, int>>& frames) {
  model::BackboneRanges ranges;
  for (size_t s = 0; s < frames.size(); s += kBatch) {
    std::vector<torch::Tensor> images;
    for (size_t i = s; i < std::min(frames.size(), s + kBatch); ++i)
      images.push_back(builder.image(frames[i].first, frames[i].second, kind));
    net->record_backbone_ranges(kind, torch::stack(images), ranges);
  }
  return ranges;
}

}  // namespace

std::string calibration_path(const std::string& run_dir) { return run_dir + "/int8_calibration.json"; }

Int8Calibration calibrate_backbones(model::ImportanceNet& net, const BatchBuilder& builder,
                                    const std::vector<std::pair<std::string, int>>& frames) {
  if (frames.empty()) throw Error("toi calibrate: no frames to calibrate on");
  torch::NoGradGuard no_grad;
  net->eval();
  Int8Calibration c;
  c.backbone_parameters = backbone_parameters_hash(net);
  c.frames = frames;
  for (auto kind : kKinds)
    if (!net->backbone(kind).is_empty()) c.ranges[kind] = ranges_of(net, kind, builder, frames);
  if (c.ranges.empty()) throw Error("toi calibrate: this model has no backbones (image-free or box-level): nothing to calibrate");
  return c;
}

void write_calibration(const std::string& path, const Int8Calibration& c) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["backbone_parameters"] = c.backbone_parameters;
  j["images"] = c.frames.size();
  j["frames"] = nlohmann::json::array();
  for (const auto& [drive, frame] : c.frames) j["frames"].push_back({drive, frame});
  for (auto kind : kKinds) {
    auto it = c.ranges.find(kind);
    if (it == c.ranges.end()) continue;
    nlohmann::json points = nlohmann::json::array();
    for (const auto& r : it->second) points.push_back({r.lo, r.hi});
    j["ranges"][model::backbone_kind_name(kind)] = points;
  }
  atomic_write(path, j.dump(1) + "\n");
}

Int8Calibration read_calibration(const std::string& path) {
  if (!file_exists(path))
    throw Error(path, 0, "no int8 calibration: run `toi calibrate --run RUN` first (model.precision=int8 needs it)");
  const nlohmann::json j = read_state_file(path, kFormat, kVersion, "int8 calibration");
  Int8Calibration c;
  try {
    c.backbone_parameters = j.at("backbone_parameters").get<std::string>();
    for (const auto& f : j.at("frames")) c.frames.emplace_back(f.at(0).get<std::string>(), f.at(1).get<int>());
    for (auto kind : kKinds) {
      const char* name = model::backbone_kind_name(kind);
      if (!j.at("ranges").contains(name)) continue;
      model::BackboneRanges ranges;
      for (const auto& p : j.at("ranges").at(name)) ranges.push_back({p.at(0).get<float>(), p.at(1).get<float>()});
      c.ranges[kind] = std::move(ranges);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, 0, std::string("malformed int8 calibration (expected backbone_parameters, frames, ranges): ") + e.what());
  }
  return c;
}

void install_backbone_precision(model::ImportanceNet& net, const std::string& run_dir) {
  net->clear_int8_backbones();
  // The heads' large products follow model.precision too (the streaming estimator then applies
  // infer.heads_precision), so that `toi eval` and `toi calibrate --check` score the whole int8 path.
  net->set_heads_precision(net->config().precision == "int8" ? model::LinearPrecision::kInt8 : model::LinearPrecision::kFp32);
  if (net->config().precision != "int8" || net->backbone(model::BackboneKind::kFrame).is_empty()) return;
  const std::string path = calibration_path(run_dir);
  const Int8Calibration c = read_calibration(path);
  if (c.backbone_parameters != backbone_parameters_hash(net))
    throw Error(path, 0, "made on other backbone weights than RUN/checkpoint.pt's: recalibrate (`toi calibrate --run RUN`)");
  try {
    net->set_int8_backbones(c.ranges, model::int8_full_range());
  } catch (const Error& e) {
    throw Error(path, 0, e.what());
  }
}

}  // namespace toi::run
