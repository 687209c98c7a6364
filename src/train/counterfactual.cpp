#include "train/counterfactual.h"

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "train/loss.h"

namespace toi::train {

data::Counterfactual counterfactual_of(model::Guidance factor) {
  switch (factor) {
    case model::Guidance::kIntention: return data::Counterfactual::kStraight;
    case model::Guidance::kSemantics: return data::Counterfactual::kSidewalk;
    case model::Guidance::kTrafficRule: return data::Counterfactual::kSolidLine;
    case model::Guidance::kNone: break;
  }
  throw Error("train.counterfactual_weight: no counterfactual world for guidance 'none'");
}

CounterfactualTargets::CounterfactualTargets(const std::vector<data::Drive>& drives) {
  namespace fs = std::filesystem;
  std::string looked;  // the folders looked in, for the error
  for (const auto& d : drives) {
    if (d.train_only()) continue;
    const std::string dir = data::rules_dir_beside(fs::path(d.annotation_file).parent_path().string());
    const std::string path = dir + "/" + d.id + ".txt";
    if (!fs::is_regular_file(path)) {
      if (looked.find(dir) == std::string::npos) looked += (looked.empty() ? "" : ", ") + dir;
      continue;
    }
    rows_[d.id] = data::read_rule_rows(path);
    files_[d.id] = path;
  }
  if (rows_.empty())
    throw Error(looked.empty() ? std::string("train.counterfactual_weight") : looked, 0,
                "train.counterfactual_weight > 0 needs the rule side files toi synth writes beside its "
                "annotations (annotations/rules/XXXX.txt); none found for the scored drives");
}

CounterfactualTargets::Targets CounterfactualTargets::of(const run::TrainBatch& batch, model::Guidance factor) const {
  const data::Counterfactual world = counterfactual_of(factor);
  const int64_t b = batch.labels.size(0), n = batch.labels.size(1);
  torch::Tensor labels = torch::zeros({b, n}), changed = torch::zeros({b, n}), supervised = torch::zeros({b, n});
  auto l = labels.accessor<float, 2>();
  auto c = changed.accessor<float, 2>();
  auto s = supervised.accessor<float, 2>();
  for (int64_t i = 0; i < b; ++i) {
    const auto& objects = batch.objects[static_cast<size_t>(i)];
    for (size_t j = 0; j < objects.size(); ++j) {
      const auto it = rows_.find(objects[j].drive_id);
      if (it == rows_.end()) continue;
      const auto row = it->second.find({objects[j].frame, objects[j].obj_id});
      if (row == it->second.end())
        throw Error(files_.at(objects[j].drive_id), 0,
                    "no row for frame " + std::to_string(objects[j].frame) + ", object " +
                        std::to_string(objects[j].obj_id) + " of the annotations (expected the side file toi synth wrote with them)");
      const int there = data::counterfactual_label(row->second, world);
      l[i][static_cast<int64_t>(j)] = static_cast<float>(there);
      c[i][static_cast<int64_t>(j)] = there != row->second.label ? 1.f : 0.f;
      s[i][static_cast<int64_t>(j)] = 1.f;
    }
  }
  const auto device = batch.labels.device();
  return {labels.to(device), changed.to(device), supervised.to(device)};
}

torch::Tensor counterfactual_loss(const model::ModelOutput& full, const std::vector<model::ModelOutput>& without,
                                  const std::vector<model::Guidance>& factors, const run::TrainBatch& batch,
                                  const CounterfactualTargets& targets, double weight, int64_t normaliser) {
  if (factors.empty()) return torch::zeros({});
  const torch::Tensor own = full.logits.detach().to(torch::kFloat).softmax(-1).select(-1, 1);  // [B, N]
  const torch::Tensor valid = batch.inputs.valid.to(torch::kFloat);
  const double denom = normaliser > 0 ? double(normaliser) : std::max(1.0, valid.sum().item<double>());
  torch::Tensor sum = torch::zeros({});
  for (size_t k = 0; k < factors.size(); ++k) {
    const auto t = targets.of(batch, factors[k]);
    const torch::Tensor target = t.changed * t.labels + (1 - t.changed) * own;
    torch::Tensor w = t.supervised * valid;
    if (batch.weights.defined()) w = w * batch.weights;
    sum = sum + (bce_terms(without[k].logits.to(torch::kFloat), target) * w).sum() / denom;
  }
  return sum * (weight / static_cast<double>(factors.size()));
}

}  // namespace toi::train
