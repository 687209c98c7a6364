#pragma once
// YOLO-style prior (the paper's weakest Table 2 row; docs/baselines.md "YOLO"): importance from
// the box alone, as a detector's objectness / class prior would give it: the last frame's box
// (cx, cy, w, h) / S, log area, log aspect -> MLP(6 -> 16 -> 2). No images, no time, no ego
// (TOI boxes carry no class, so the class prior is what the box shape implies).
#include "model/baselines/baseline_head.h"

namespace toi::model {

class YoloPriorHeadImpl : public BaselineHeadImpl {
 public:
  explicit YoloPriorHeadImpl(const ModelConfig& config);
  ModelOutput forward(const HeadInputs& in, const torch::Tensor& box_embedding) override;

 private:
  double input_size_;
  torch::nn::Sequential mlp_{nullptr};  // Linear(6, 16) ReLU Linear(16, 2)
};

}  // namespace toi::model
