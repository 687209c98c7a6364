#pragma once
// Shared by the model tests: the tiny config and random clip batches.
#include <torch/torch.h>

#include <string>

#include "config/experiment.h"
#include "model/batch.h"
#include "model/config.h"

namespace toi::test {

inline ExperimentConfig config_file(const std::string& name) {
  return load_config(std::string(TOI_SOURCE_DIR) + "/configs/" + name);
}
inline model::ModelConfig tiny_config() { return config_file("tiny.yaml").model; }
inline int tiny_clip_length() { return config_file("tiny.yaml").data.clip_length; }

// A random batch of `b` clips with `n` object slots and `t` frames; clip i has valid[i] objects
// (the rest is padding with random boxes). Boxes lie inside the S x S image.
inline model::ClipBatch random_batch(const model::ModelConfig& c, int64_t b, int64_t n, int64_t t,
                                     const std::vector<int64_t>& valid_counts, bool images = true) {
  const int64_t s = c.input_size;
  model::ClipBatch batch;
  if (images) {
    batch.frames = torch::rand({b, t, 3, s, s});
    batch.flows = torch::rand({b, t, 3, s, s});
    batch.semantic = torch::rand({b, 3, s, s});
  }
  torch::Tensor xy = torch::rand({b, n, 1, 2}) * (0.6 * s);
  torch::Tensor wh = torch::rand({b, n, 1, 2}) * (0.3 * s) + 4.0;
  torch::Tensor drift = torch::cumsum(torch::randn({b, n, t, 2}) * 1.5, 2);
  torch::Tensor lo = (xy + drift).clamp(0, s - 8.0);
  torch::Tensor hi = (lo + wh).clamp_max(s - 1.0);
  batch.boxes = torch::cat({lo, hi}, 3);  // [B, N, T, 4]
  batch.valid = torch::zeros({b, n}, torch::kBool);
  for (int64_t i = 0; i < b; ++i) batch.valid[i].narrow(0, 0, valid_counts[i]).fill_(true);
  batch.lanes = torch::rand({b, c.lanes, c.lane_points, 2});
  batch.lane_valid = torch::rand({b, c.lanes}) > 0.3;
  batch.yaw_rate = torch::randn({b}) * 4.0;
  if (c.box_features > 0) batch.box_features = torch::rand({b, n, c.box_features});
  return batch;
}

}  // namespace toi::test
