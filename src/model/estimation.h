#pragma once
// Object Importance Estimation (paper 4.5), and the two encoders beyond the paper: the
// box-geometry stream and the ego (intention / E) embedding of image-free mode.
#include <torch/torch.h>

#include "model/config.h"

namespace toi::model {

class ObjectImportanceEstimationImpl : public torch::nn::Module {
 public:
  // spatial_features: 2C * R * R, the flattened size of f_{o-i-s} (0: no spatial branch).
  ObjectImportanceEstimationImpl(const ModelConfig& config, int64_t spatial_features);
  // f_ois: [V, R*R, 2C] tokens -> u = ReLU(LN(Linear(2C*R*R, H)(f_{o-i-s} as [2C, R, R])))
  // [V, H].
  torch::Tensor spatial_embedding(const torch::Tensor& f_ois);
  // z: [B, N, H] the summed object feature -> logits [B, N, 2] = MLP(H -> 128 -> 2)(z).
  torch::Tensor forward(const torch::Tensor& z);
  torch::nn::Linear spatial_linear() const { return spatial_linear_; }
  torch::nn::LayerNorm spatial_norm() const { return spatial_norm_; }

 private:
  torch::nn::Linear spatial_linear_{nullptr};  // Linear(2C*R*R, H)
  torch::nn::LayerNorm spatial_norm_{nullptr};
  torch::nn::Linear hidden_{nullptr}, out_{nullptr};  // MLP(H, {128, 2})
};
TORCH_MODULE(ObjectImportanceEstimation);

// Per-frame box features of a trajectory: boxes [B, N, T, 4] x1y1x2y2 input px ->
// [B, N, T, 8] = (cx, cy, w, h) / S and their change from the previous frame (0 at t = 0).
torch::Tensor box_trajectory_features(const torch::Tensor& boxes, double input_size);

// Box-geometry stream: per-frame Linear(8, 64) + ReLU, pooled over T (last frame, mean), then
// Linear(128, H) + LN + ReLU. T-independent (any clip length). boxes [B, N, T, 4] -> [B, N, H].
class GeometryEncoderImpl : public torch::nn::Module {
 public:
  explicit GeometryEncoderImpl(const ModelConfig& config);
  torch::Tensor forward(const torch::Tensor& boxes);

 private:
  double input_size_;
  torch::nn::Linear frame_{nullptr}, pooled_{nullptr};
  torch::nn::LayerNorm norm_{nullptr};
};
TORCH_MODULE(GeometryEncoder);

// Hand-feature stream: per-object features x [B, N, F] (src/baselines "box" set) -> normalised
// by statistics of the training objects (fit(): quantile -> each feature's empirical CDF at Q =
// 101 knots, linearly interpolated, mapped to [-1, 1]; zscore -> (x - mean) / std), then
// Linear(F, H) + ReLU + Dropout + Linear(H, H) + LN + ReLU -> [B, N, H]. Before fit() the
// normalisation is the identity.
class BoxFeatureEncoderImpl : public torch::nn::Module {
 public:
  explicit BoxFeatureEncoderImpl(const ModelConfig& config);
  void fit(const torch::Tensor& x);              // x [M, F]
  torch::Tensor normalise(const torch::Tensor& x) const;  // [..., F] -> [..., F]
  torch::Tensor forward(const torch::Tensor& x);  // [B, N, F] -> [B, N, H]

 private:
  int64_t features_;
  bool quantile_;
  torch::Tensor knots_;  // [F, Q] buffer: quantiles of each feature (quantile)
  torch::Tensor mean_, inv_std_;  // [F] buffers (zscore)
  torch::Tensor fitted_;          // [] buffer: 1 once fit() ran
  torch::nn::Linear in_{nullptr}, out_{nullptr};
  torch::nn::Dropout dropout_{nullptr};
  torch::nn::LayerNorm norm_{nullptr};
};
TORCH_MODULE(BoxFeatureEncoder);

// Ego embedding (image-free mode): [one-hot intention (left, straight, right), E / beta] ->
// Linear(4, H) + LN + ReLU. yaw_rate [B] deg/s -> [B, H].
class EgoEncoderImpl : public torch::nn::Module {
 public:
  explicit EgoEncoderImpl(const ModelConfig& config);
  torch::Tensor forward(const torch::Tensor& yaw_rate);

 private:
  double beta_;
  torch::nn::Linear linear_{nullptr};
  torch::nn::LayerNorm norm_{nullptr};
};
TORCH_MODULE(EgoEncoder);

}  // namespace toi::model
