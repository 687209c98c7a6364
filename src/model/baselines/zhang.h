#pragma once
// Zhang, Tawari, Martin, Crandall (ICRA 2020; docs/baselines.md "Zhang"): an interaction graph
// over the objects and one global (ego / scene) node, RGB clip only. Nodes: each object's ROI
// features of V averaged over the clip (stand-in for I3D's temporal pooling) -> Linear(C*R*R, H)
// + LN + ReLU; the global node from the last frame's V map, average-pooled -> Linear(C, H) + LN +
// ReLU. model.graph_layers residual graph convolutions x <- x + ReLU(LN(W (A x))) with learned
// edges A = softmax(theta(x) phi(x)^T / sqrt(H)) over the valid nodes (self-loops included).
// Per object: MLP([node; global] 2H -> oie_hidden -> 2). image_free: nodes from the box
// trajectory (GeometryEncoder), the global node a learned vector.
#include <vector>

#include "model/baselines/baseline_head.h"
#include "model/estimation.h"

namespace toi::model {

class ZhangHeadImpl : public BaselineHeadImpl {
 public:
  ZhangHeadImpl(const ModelConfig& config, int64_t channels);
  ModelOutput forward(const HeadInputs& in, const torch::Tensor& box_embedding) override;

 private:
  // x: [B, M, H] nodes, key_valid: [B, M] bool -> [B, M, H] after one residual graph convolution.
  torch::Tensor graph_convolution(size_t layer, const torch::Tensor& x, const torch::Tensor& key_valid);

  bool images_;
  int64_t hidden_;
  torch::nn::Linear node_{nullptr}, global_{nullptr};   // Linear(C*R*R, H), Linear(C, H)
  torch::nn::LayerNorm node_norm_{nullptr}, global_norm_{nullptr};
  GeometryEncoder geometry_{nullptr};                   // image_free nodes
  torch::Tensor global_token_;                          // [H] image_free global node
  std::vector<torch::nn::Linear> theta_, phi_, weight_; // per layer: Linear(H, H) each
  std::vector<torch::nn::LayerNorm> norm_;
  torch::nn::Sequential head_{nullptr};                 // Linear(2H, oie_hidden) ReLU Linear(., 2)
};

}  // namespace toi::model
