#include "model/guidance.h"
#include "model/fp32_ops.h"

#include <cmath>

#include "core/error.h"
#include "model/object_features.h"

namespace toi::model {

torch::Tensor intention_class(const torch::Tensor& yaw_rate, double beta) {
  return (yaw_rate > beta).to(torch::kLong) - (yaw_rate < -beta).to(torch::kLong);
}

torch::Tensor intention_mask(const torch::Tensor& intention, int64_t h, int64_t w, double a, double b) {
  torch::Tensor col = torch::arange(w, torch::kLong);
  // Halves exclude the middle column of an odd width; the middle band is 4 of 10 columns.
  torch::Tensor right = 2 * col + 1 > w, left = 2 * col + 1 < w;
  torch::Tensor middle = (col >= (3 * w) / 10) & (col < (7 * w + 9) / 10);
  auto row = [&](const torch::Tensor& high) {  // [w] float: b where high, a elsewhere
    return torch::where(high, torch::full({w}, b), torch::full({w}, a));
  };
  torch::Tensor masks = torch::stack({row(left), row(middle), row(right)});  // m_r, m_s, m_l: [3, w]
  torch::Tensor which = (intention.to(torch::kCPU, torch::kLong) + 1);      // -1, 0, +1 -> 0, 1, 2
  return masks.index_select(0, which).unsqueeze(1).expand({intention.size(0), h, w}).contiguous();
}

torch::Tensor attention_heads(torch::nn::MultiheadAttention attention, const torch::Tensor& q, const torch::Tensor& k,
                              const torch::Tensor& v) {
  namespace F = torch::nn::functional;
  const int64_t e = q.size(2), heads = attention->options.num_heads(), head_dim = e / heads;
  const int64_t lq = q.size(0), n = q.size(1);
  auto heads_first = [&](const torch::Tensor& x) {  // [L, V, E] -> [V*heads, L, hd]
    return x.contiguous().view({x.size(0), n * heads, head_dim}).transpose(0, 1);
  };
  torch::Tensor weights = F::softmax(torch::bmm(heads_first(q), heads_first(k).transpose(1, 2)), -1);
  weights = F::dropout(weights, F::DropoutFuncOptions().p(attention->options.dropout()).training(attention->is_training()));
  torch::Tensor out = torch::bmm(weights, heads_first(v));  // [V*heads, Lq, hd]
  return out.transpose(0, 1).contiguous().view({lq, n, e});
}

std::vector<torch::Tensor> scene_keys_values(torch::nn::MultiheadAttention attention, const torch::Tensor& kv,
                                             const torch::Tensor& clip_index) {
  const int64_t e = attention->options.embed_dim();
  return torch::nn::functional::linear(kv, attention->in_proj_weight.slice(0, e), attention->in_proj_bias.slice(0, e))
      .index_select(1, clip_index)
      .chunk(2, -1);
}

namespace {

// torch::nn::MultiheadAttention (LibTorch 1.13's multi_head_attention_forward, same operations
// in the same order, so the same autocast casts) for queries whose keys and values are shared by
// the objects of one clip: the scene is projected once per clip, not once per object (at paper
// size 100 x 1024 x 2048 MACs an object, a quarter of the heads' work).
// q: [Lq, V, E]; kv: [Lk, B, E]; clip_index: [V] int64 in [0, B) -> [Lq, V, E].
torch::Tensor shared_scene_attention(torch::nn::MultiheadAttention attention, const torch::Tensor& q,
                                     const torch::Tensor& kv, const torch::Tensor& clip_index) {
  namespace F = torch::nn::functional;
  const int64_t e = q.size(2), head_dim = e / attention->options.num_heads();
  const torch::Tensor& w = attention->in_proj_weight;
  const torch::Tensor& b = attention->in_proj_bias;
  torch::Tensor query = F::linear(q, w.slice(0, 0, e), b.slice(0, 0, e)) * (1.0 / std::sqrt(head_dim));
  const auto key_value = scene_keys_values(attention, kv, clip_index);  // 2 x [Lk, V, E]
  torch::Tensor out = attention_heads(attention, query, key_value[0], key_value[1]);
  return F::linear(out, attention->out_proj->weight, attention->out_proj->bias);
}

}  // namespace

DriverIntentionSemanticsGuidanceImpl::DriverIntentionSemanticsGuidanceImpl(const ModelConfig& config,
                                                                           int64_t channels)
    : config_(config) {
  project_ = register_module("project", torch::nn::Conv2d(torch::nn::Conv2dOptions(channels, 2 * channels, 1)));
  attention_ = register_module(
      "attention", torch::nn::MultiheadAttention(torch::nn::MultiheadAttentionOptions(2 * channels, config.heads)));
}

torch::Tensor DriverIntentionSemanticsGuidanceImpl::forward(const torch::Tensor& f_os, const torch::Tensor& scene_maps,
                                                            const torch::Tensor& yaw_rate,
                                                            const torch::Tensor& clip_index) {
  torch::Tensor q = f_os.transpose(0, 1);  // [R*R, V, 2C]
  return shared_scene_attention(attention_, q, scene_tokens(scene_maps, yaw_rate), clip_index).transpose(0, 1) + f_os;
}

torch::Tensor DriverIntentionSemanticsGuidanceImpl::scene_tokens(const torch::Tensor& scene_maps,
                                                                 const torch::Tensor& yaw_rate) {
  torch::Tensor fs = project_->forward(scene_maps);  // f_s: [B, 2C, h, w]
  if (config_.use_intention && !intention_off_) {
    torch::Tensor m = intention_mask(intention_class(yaw_rate, config_.beta), fs.size(2), fs.size(3),
                                     config_.mask_a, config_.mask_b);
    fs = fs * m.to(fs.device(), fs.scalar_type()).unsqueeze(1);  // f_{i-s}
  }
  return fs.flatten(2).permute({2, 0, 1});  // [h*w, B, 2C]
}

torch::Tensor lanes_relative_to_objects(const torch::Tensor& lanes, const torch::Tensor& lane_valid,
                                        const torch::Tensor& boxes_last, double input_size) {
  const int64_t b = boxes_last.size(0), n = boxes_last.size(1);
  torch::Tensor centre = torch::stack(
      {(boxes_last.select(2, 0) + boxes_last.select(2, 2)) / (2.0 * input_size), boxes_last.select(2, 3) / input_size},
      2);                                                                      // [B, N, 2]
  torch::Tensor rel = lanes.unsqueeze(1) - centre.view({b, n, 1, 1, 2});      // [B, N, L, P, 2]
  rel = rel * lane_valid.view({b, 1, -1, 1, 1}).to(rel.dtype());
  return rel.flatten(2);
}

torch::Tensor gate_coefficient(const torch::Tensor& p, double alpha, const std::string& mode) {
  torch::Tensor hard = torch::where(p.detach() < 0.5, torch::ones_like(p), torch::full_like(p, alpha));
  if (mode == "hard") return hard;
  torch::Tensor soft = 1.0 - p * (1.0 - alpha);
  if (mode == "soft") return soft;
  if (mode == "ste") return hard + (soft - soft.detach());
  throw Error("gate mode '" + mode + "' (expected hard | ste | soft)");
}

TrafficRuleGuidanceImpl::TrafficRuleGuidanceImpl(const ModelConfig& config) : config_(config) {
  const int64_t hidden = config.hidden;
  if (config.use_interaction) {
    lane_linear_ = register_module("lane_linear", torch::nn::Linear(2 * config.lanes * config.lane_points, hidden));
    lane_norm_ = register_module("lane_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({hidden})));
    attention_ = register_module(
        "attention", torch::nn::MultiheadAttention(torch::nn::MultiheadAttentionOptions(hidden, config.heads)));
  }
  if (config.use_weighting) gate_ = register_module("gate", torch::nn::Linear(hidden, 1));
}

TrafficRuleOutput TrafficRuleGuidanceImpl::forward(const torch::Tensor& base, const torch::Tensor& lanes_rel,
                                                   const torch::Tensor& valid) {
  TrafficRuleOutput out;
  torch::Tensor fm = base;  // f^m_{o-l}
  if (config_.use_interaction) {
    torch::Tensor fl = torch::relu(layer_norm_fp32(lane_norm_, lane_linear_->forward(lanes_rel)));  // f_l: [B, N, H]
    torch::Tensor q = fl.transpose(0, 1), kv = base.transpose(0, 1);                       // [N, B, H]
    torch::Tensor y = masked_attention_fp32(attention_, q, kv, kv, object_padding_mask(valid));
    fm = y.transpose(0, 1) + base;
  }
  if (config_.use_weighting) {
    out.p = torch::sigmoid(gate_->forward(fm)).squeeze(2);
    out.pc = gate_coefficient(out.p, config_.alpha, config_.gate);
    fm = fm * out.pc.unsqueeze(2);
  }
  out.f_ol = fm;
  return out;
}

}  // namespace toi::model
