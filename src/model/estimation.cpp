#include "model/estimation.h"
#include "model/fp32_ops.h"

#include "model/guidance.h"

namespace toi::model {
namespace {
constexpr int64_t kGeometryFrameWidth = 64;  // per-frame box embedding
constexpr double kChangeScale = 10.0;        // per-frame box changes are ~0.01 of S: scale to ~0.1
}  // namespace

ObjectImportanceEstimationImpl::ObjectImportanceEstimationImpl(const ModelConfig& config, int64_t spatial_features) {
  const int64_t hidden = config.hidden;
  if (spatial_features > 0) {
    spatial_linear_ = register_module("spatial_linear", torch::nn::Linear(spatial_features, hidden));
    spatial_norm_ = register_module("spatial_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({hidden})));
  }
  hidden_ = register_module("mlp_hidden", torch::nn::Linear(hidden, config.oie_hidden));
  out_ = register_module("mlp_out", torch::nn::Linear(config.oie_hidden, 2));
}

torch::Tensor ObjectImportanceEstimationImpl::spatial_embedding(const torch::Tensor& f_ois) {
  torch::Tensor x = f_ois.transpose(1, 2).flatten(1);  // [V, 2C * R * R] in (channel, row, column) order
  return torch::relu(layer_norm_fp32(spatial_norm_, spatial_linear_->forward(x)));
}

torch::Tensor ObjectImportanceEstimationImpl::forward(const torch::Tensor& z) {
  return out_->forward(torch::relu(hidden_->forward(z)));
}

torch::Tensor box_trajectory_features(const torch::Tensor& boxes, double input_size) {
  torch::Tensor x1 = boxes.select(3, 0), y1 = boxes.select(3, 1), x2 = boxes.select(3, 2), y2 = boxes.select(3, 3);
  torch::Tensor f = torch::stack({(x1 + x2) / 2.0, (y1 + y2) / 2.0, x2 - x1, y2 - y1}, 3) / input_size;
  torch::Tensor change = torch::zeros_like(f);
  if (f.size(2) > 1) {
    change = torch::cat({torch::zeros_like(f.narrow(2, 0, 1)), f.narrow(2, 1, f.size(2) - 1) - f.narrow(2, 0, f.size(2) - 1)}, 2);
  }
  return torch::cat({f, change * kChangeScale}, 3);  // [B, N, T, 8]
}

GeometryEncoderImpl::GeometryEncoderImpl(const ModelConfig& config) : input_size_(config.input_size) {
  frame_ = register_module("frame", torch::nn::Linear(8, kGeometryFrameWidth));
  pooled_ = register_module("pooled", torch::nn::Linear(2 * kGeometryFrameWidth, config.hidden));
  norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({config.hidden})));
}

torch::Tensor GeometryEncoderImpl::forward(const torch::Tensor& boxes) {
  torch::Tensor e = torch::relu(frame_->forward(box_trajectory_features(boxes, input_size_)));  // [B, N, T, 64]
  torch::Tensor pooled = torch::cat({e.select(2, e.size(2) - 1), e.mean(2)}, 2);              // [B, N, 128]
  return torch::relu(layer_norm_fp32(norm_, pooled_->forward(pooled)));
}

namespace {
constexpr int64_t kQuantileKnots = 101;
}  // namespace

BoxFeatureEncoderImpl::BoxFeatureEncoderImpl(const ModelConfig& config)
    : features_(config.box_features), quantile_(config.box_norm == "quantile") {
  // Identity until fit(): knots 0..1 map [0, 1] onto [-1, 1]; mean 0 and std 1.
  knots_ = register_buffer("knots", torch::linspace(0, 1, kQuantileKnots).repeat({features_, 1}));
  mean_ = register_buffer("mean", torch::zeros({features_}));
  inv_std_ = register_buffer("inv_std", torch::ones({features_}));
  fitted_ = register_buffer("fitted", torch::zeros({}));
  in_ = register_module("in", torch::nn::Linear(features_, config.hidden));
  dropout_ = register_module("dropout", torch::nn::Dropout(config.box_dropout));
  out_ = register_module("out", torch::nn::Linear(config.hidden, config.hidden));
  norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({config.hidden})));
}

void BoxFeatureEncoderImpl::fit(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 2 && x.size(1) == features_ && x.size(0) > 0,
              "BoxFeatureEncoder::fit: expected [M, ", features_, "] features");
  torch::NoGradGuard no_grad;
  torch::Tensor xf = x.to(torch::kFloat);
  torch::Tensor q = torch::linspace(0, 1, kQuantileKnots);
  knots_.copy_(torch::quantile(xf, q, 0).transpose(0, 1).contiguous());  // [F, Q]
  mean_.copy_(xf.mean(0));
  inv_std_.copy_(1.0 / xf.std(0).clamp_min(1e-6));
  fitted_.fill_(1);
}

torch::Tensor BoxFeatureEncoderImpl::normalise(const torch::Tensor& x) const {
  if (!quantile_) return (x - mean_) * inv_std_;
  // Piecewise-linear empirical CDF per feature: position among the knots, / (Q - 1).
  torch::Tensor flat = x.reshape({-1, features_}).transpose(0, 1).contiguous();      // [F, M]
  torch::Tensor idx = torch::searchsorted(knots_, flat).clamp(1, kQuantileKnots - 1);  // [F, M]
  torch::Tensor lo = knots_.gather(1, idx - 1), hi = knots_.gather(1, idx);
  torch::Tensor width = hi - lo;
  torch::Tensor frac = torch::where(width > 0, (flat - lo) / width.clamp_min(1e-12),
                                    torch::zeros_like(flat))
                           .clamp(0, 1);
  torch::Tensor u = ((idx - 1).to(torch::kFloat) + frac) / static_cast<double>(kQuantileKnots - 1);
  u = torch::where(flat <= knots_.select(1, 0).unsqueeze(1), torch::zeros_like(u), u);
  u = torch::where(flat >= knots_.select(1, kQuantileKnots - 1).unsqueeze(1), torch::ones_like(u), u);
  return (u * 2.0 - 1.0).transpose(0, 1).reshape(x.sizes());
}

torch::Tensor BoxFeatureEncoderImpl::forward(const torch::Tensor& x) {
  torch::Tensor h = torch::relu(in_->forward(normalise(x.to(torch::kFloat))));
  return torch::relu(layer_norm_fp32(norm_, out_->forward(dropout_->forward(h))));
}

EgoEncoderImpl::EgoEncoderImpl(const ModelConfig& config) : beta_(config.beta) {
  linear_ = register_module("linear", torch::nn::Linear(4, config.hidden));
  norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({config.hidden})));
}

torch::Tensor EgoEncoderImpl::forward(const torch::Tensor& yaw_rate) {
  torch::Tensor cls = intention_class(yaw_rate, beta_);
  torch::Tensor x = torch::stack({(cls == 1).to(yaw_rate.dtype()), (cls == 0).to(yaw_rate.dtype()),
                                  (cls == -1).to(yaw_rate.dtype()), yaw_rate / beta_}, 1);  // [B, 4]
  return torch::relu(layer_norm_fp32(norm_, linear_->forward(x)));
}

}  // namespace toi::model
