#include "model/baselines/li.h"

#include "core/error.h"
#include "model/fp32_ops.h"
#include "model/guidance.h"

namespace toi::model {

LiHeadImpl::LiHeadImpl(const ModelConfig& c, int64_t channels)
    : images_(!c.image_free), k_(c.future_frames), beta_(c.beta), aux_weight_(c.aux_weight) {
  const int64_t h = c.hidden;
  auto ln = [&](const std::string& name) {
    return register_module(name, torch::nn::LayerNorm(torch::nn::LayerNormOptions({h})));
  };
  geometry_ = register_module("geometry", GeometryEncoder(c));
  if (images_) {
    visual_ = register_module("visual", torch::nn::Linear(channels * c.roi_size * c.roi_size, h));
    visual_norm_ = ln("visual_norm");
  }
  ego_ = register_module("ego", torch::nn::Linear(2, h));
  ego_norm_ = ln("ego_norm");
  if (c.graph_layers < 1) throw Error("model.graph_layers must be >= 1");
  for (int l = 0; l < c.graph_layers; ++l) {
    const std::string s = std::to_string(l);
    attention_.push_back(register_module(
        "attention" + s, torch::nn::MultiheadAttention(torch::nn::MultiheadAttentionOptions(h, c.heads))));
    norm_.push_back(ln("attention_norm" + s));
  }
  head_ = register_module("head", torch::nn::Sequential(torch::nn::Linear(2 * h, c.oie_hidden), torch::nn::ReLU(),
                                                        torch::nn::Linear(c.oie_hidden, 2)));
  action_ = register_module("action", torch::nn::Linear(h, 3));
  trajectory_ = register_module("trajectory", torch::nn::Linear(h, 2 * k_));
}

torch::Tensor LiHeadImpl::auxiliary_loss(const torch::Tensor& ego, const HeadInputs& in) {
  const torch::Tensor future_yaw = in.future_yaw_rate.to(torch::kFloat);   // [B, K]
  const torch::Tensor future_speed = in.future_speed.to(torch::kFloat);   // [B, K]
  // classes 0 right, 1 straight, 2 left (intention_class gives -1 / 0 / +1)
  torch::Tensor action = intention_class(future_yaw.mean(1), beta_) + 1;
  torch::Tensor ce = torch::nn::functional::cross_entropy(action_->forward(ego), action);
  torch::Tensor target = torch::cat({future_speed, future_yaw}, 1) / 10.0;  // [B, 2K]
  torch::Tensor mse = torch::mse_loss(trajectory_->forward(ego), target);
  return aux_weight_ * (ce + mse);
}

ModelOutput LiHeadImpl::forward(const HeadInputs& in, const torch::Tensor&) {
  const torch::Tensor& valid = in.valid;
  const int64_t b = valid.size(0), n = valid.size(1);
  torch::Tensor nodes = geometry_->forward(in.boxes);  // [B, N, H]
  if (images_) nodes = nodes + torch::relu(visual_norm_->forward(visual_->forward(in.frame_roi_mean.flatten(2))));
  torch::Tensor ego = torch::relu(ego_norm_->forward(ego_->forward(ego_state(in, 0))));  // [B, H]
  torch::Tensor x = torch::cat({ego.unsqueeze(1), nodes}, 1).transpose(0, 1);            // [1 + N, B, H]
  torch::Tensor ignore = torch::cat({torch::zeros({b, 1}, torch::kBool), valid.logical_not()}, 1);  // [B, 1 + N]
  for (size_t l = 0; l < attention_.size(); ++l)
    x = layer_norm_fp32(norm_[l], x + masked_attention_fp32(attention_[l], x, x, x, ignore));
  x = x.transpose(0, 1);                                                                  // [B, 1 + N, H]
  torch::Tensor objects = x.narrow(1, 1, n), ego_out = x.select(1, 0);
  ModelOutput out = output_of(head_->forward(torch::cat({objects, ego_out.unsqueeze(1).expand({-1, n, -1})}, 2)), valid);
  if (is_training() && in.future_yaw_rate.defined() && in.future_speed.defined() && in.future_yaw_rate.size(1) == k_)
    out.aux_loss = auxiliary_loss(ego_out, in);
  return out;
}

}  // namespace toi::model
