#pragma once
// Ohn-Bar & Trivedi (Pattern Recognition 2017; docs/baselines.md "Ohn-Bar") with its visual part:
// M_v(ost) + M_a(st) joined. Object: its ROI features of V averaged over the clip (object over
// time; the shared ResNet18 in place of their fine-tuned VGG-16) -> Linear(C*R*R, H) + LN + ReLU;
// spatial context: the last frame's V map average-pooled -> Linear(C, H) + LN + ReLU; attributes:
// the model.box_features hand features (the shared BoxFeatureEncoder, the image-free half; the
// box-level `ohnbar` kind is their attribute model alone). The three are summed -> MLP(H ->
// oie_hidden -> 2). image_free: attributes alone.
#include "model/baselines/baseline_head.h"

namespace toi::model {

class OhnBarVisualHeadImpl : public BaselineHeadImpl {
 public:
  OhnBarVisualHeadImpl(const ModelConfig& config, int64_t channels);
  ModelOutput forward(const HeadInputs& in, const torch::Tensor& box_embedding) override;

 private:
  bool images_;
  torch::nn::Linear object_{nullptr}, context_{nullptr};  // Linear(C*R*R, H), Linear(C, H)
  torch::nn::LayerNorm object_norm_{nullptr}, context_norm_{nullptr};
  torch::nn::Sequential head_{nullptr};                  // Linear(H, oie_hidden) ReLU Linear(., 2)
};

}  // namespace toi::model
