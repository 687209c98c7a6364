#pragma once
// Li, Gang, Ma, Tomizuka, Choi (ICRA 2022; docs/baselines.md "Li"): relational reasoning over
// the objects and an ego node, with the ego car's future action and trajectory as auxiliary
// supervision. Object nodes: past states (box trajectory, the shared GeometryEncoder) + visual
// features (ROI features of V averaged over the clip -> Linear(C*R*R, H) + LN + ReLU). The ego
// node: its velocity (speed and yaw rate now) -> Linear(2, H) + LN + ReLU. model.graph_layers
// layers of graph attention (MHSA over the 1 + N valid nodes, residual + LN). Heads:
// importance MLP([node; ego] 2H -> oie_hidden -> 2); ego action Linear(H, 3) (left / straight /
// right of the mean yaw rate over the next K = model.future_frames frames, threshold beta);
// ego trajectory Linear(H, 2K) (the next K speeds / 10 and yaw rates / 10). In training, with
// the targets in the batch: aux_loss = model.aux_weight x (cross-entropy + mean squared error).
// image_free: nodes from the box trajectory alone. The semi-supervised stage is not built.
#include <vector>

#include "model/baselines/baseline_head.h"
#include "model/estimation.h"

namespace toi::model {

class LiHeadImpl : public BaselineHeadImpl {
 public:
  LiHeadImpl(const ModelConfig& config, int64_t channels);
  ModelOutput forward(const HeadInputs& in, const torch::Tensor& box_embedding) override;

 private:
  // ego: [B, H] the ego node after the graph -> the weighted auxiliary loss (scalar).
  torch::Tensor auxiliary_loss(const torch::Tensor& ego, const HeadInputs& in);

  bool images_;
  int64_t k_;
  double beta_, aux_weight_;
  GeometryEncoder geometry_{nullptr};            // boxes [B, N, T, 4] -> [B, N, H]
  torch::nn::Linear visual_{nullptr}, ego_{nullptr};
  torch::nn::LayerNorm visual_norm_{nullptr}, ego_norm_{nullptr};
  std::vector<torch::nn::MultiheadAttention> attention_;  // MHSA(H, heads) per layer
  std::vector<torch::nn::LayerNorm> norm_;
  torch::nn::Sequential head_{nullptr};          // Linear(2H, oie_hidden) ReLU Linear(., 2)
  torch::nn::Linear action_{nullptr}, trajectory_{nullptr};  // Linear(H, 3), Linear(H, 2K)
};

}  // namespace toi::model
