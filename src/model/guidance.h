#pragma once
// The two top-down guidance modules: Driver Intention and Semantics Guidance (paper 4.3) and
// Traffic Rule Guidance (paper 4.4).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "model/config.h"

namespace toi::model {

// Intention of each clip from the ego yaw rate E (deg/s, + = left): +1 left (E > beta),
// -1 right (E < -beta), 0 straight. yaw_rate: [B] -> [B] int64.
torch::Tensor intention_class(const torch::Tensor& yaw_rate, double beta);
// Intention masks (paper eq. 5-6) of size [B, h, w]: m_l has b on the right half, m_r on the
// left half, m_s on the middle 4 of 10 columns (columns [floor(0.3 w), ceil(0.7 w))), a elsewhere.
torch::Tensor intention_mask(const torch::Tensor& intention, int64_t h, int64_t w, double a, double b);

class DriverIntentionSemanticsGuidanceImpl : public torch::nn::Module {
 public:
  // channels: C of the scene map (N_G output; N_V's when use_semantics=false).
  DriverIntentionSemanticsGuidanceImpl(const ModelConfig& config, int64_t channels);
  // f_os: [V, R*R, 2C] object cells; scene_maps: [B, C, h, w]; yaw_rate: [B] deg/s;
  // clip_index: [V] int64 (clip of each object) -> f_{o-i-s}: [V, R*R, 2C]
  // = MHCA(query f_{o,s}, key/value f_{i-s} = conv1x1(scene) * m) + f_{o,s}.
  torch::Tensor forward(const torch::Tensor& f_os, const torch::Tensor& scene_maps,
                        const torch::Tensor& yaw_rate, const torch::Tensor& clip_index);
  // f_{i-s} as attention tokens: scene_maps [B, C, h, w], yaw_rate [B] -> [h*w, B, 2C].
  torch::Tensor scene_tokens(const torch::Tensor& scene_maps, const torch::Tensor& yaw_rate);
  // The same from f_s [B, 2C, h, w], the projection already made (the folded path makes it in
  // the heads' precision): the intention mask, then the tokens.
  torch::Tensor guided_tokens(torch::Tensor fs, const torch::Tensor& yaw_rate) const;
  torch::nn::Conv2d projection() const { return project_; }
  torch::nn::MultiheadAttention attention() const { return attention_; }
  // Reasons (run/explain.h): m = 1 everywhere while set, as use_intention=false, at inference.
  void set_intention_off(bool off) { intention_off_ = off; }

 private:
  ModelConfig config_;
  bool intention_off_ = false;
  torch::nn::Conv2d project_{nullptr};                   // 1x1 conv C -> 2C
  torch::nn::MultiheadAttention attention_{nullptr};     // MHCA(2C, 8)
};
TORCH_MODULE(DriverIntentionSemanticsGuidance);

// Multi-head attention up to (not including) its output projection, on projected inputs:
// queries q [Lq, V, E] times q_scale (1 / sqrt(E / heads) when q is not yet scaled), k / v
// [Lk, B, E] -> [Lq, V, E] (the heads' outputs concatenated); object o attends to the keys of
// kv_index[o] ([V] int64; undefined: B == V and o attends to its own); dropout as the module's
// options and mode say.
// fp32 inference on the oneDNN backend (no grad, no dropout, unit stride in E) runs as two oneDNN
// matmuls batched over (object, head) and a softmax, reading q, k and v where they lie through
// strides (no per-head copies, no gathered keys); equal to
// the operations of LibTorch's MultiheadAttention up to float summation order (test). bf16 (that
// path only): the two products read q, k, v and P in bf16 (fp32 sums, softmax and output), for
// the reduced-precision heads on a CPU with native bf16; where the sizes allow, in one pass per
// (object, head) that keeps the scores in registers (model/bf16_attention.h).
torch::Tensor attention_heads(torch::nn::MultiheadAttention attention, const torch::Tensor& q, const torch::Tensor& k,
                              const torch::Tensor& v, const torch::Tensor& kv_index = {}, bool bf16 = false,
                              double q_scale = 1.0);
// The scene's keys and values, projected once per clip: kv [Lk, B, E] -> 2 x [Lk, B, E] (views).
std::vector<torch::Tensor> scene_keys_values(torch::nn::MultiheadAttention attention, const torch::Tensor& kv);

// L relative to each object's bottom-centre at the last frame: lanes [B, L, P, 2] (x, y) / S,
// lane_valid [B, L], boxes_last [B, N, 4] input px -> [B, N, L*P*2]; missing lanes stay 0.
torch::Tensor lanes_relative_to_objects(const torch::Tensor& lanes, const torch::Tensor& lane_valid,
                                        const torch::Tensor& boxes_last, double input_size);

// The interaction weighting coefficient p_c from the gate probability p ([...], in [0, 1]):
// hard: 1 if p < 0.5 else alpha (no gradient); soft: 1 - p (1 - alpha);
// ste: the hard value forward, the soft gradient backward.
torch::Tensor gate_coefficient(const torch::Tensor& p, double alpha, const std::string& mode);

struct TrafficRuleOutput {
  torch::Tensor f_ol;  // [B, N, H] f_{o-l}
  torch::Tensor p;     // [B, N] gate probability (undefined without weighting)
  torch::Tensor pc;    // [B, N] p_c (undefined without weighting)
};

class TrafficRuleGuidanceImpl : public torch::nn::Module {
 public:
  explicit TrafficRuleGuidanceImpl(const ModelConfig& config);
  // base: [B, N, H] the object feature refined (f_{o,t}); lanes_rel: [B, N, L*P*2];
  // valid: [B, N] bool. f^m = MHCA(query f_l, key/value base across objects) + base;
  // f_{o-l} = f^m * p_c, p = Sigmoid(Linear(H, 1)(f^m)).
  TrafficRuleOutput forward(const torch::Tensor& base, const torch::Tensor& lanes_rel,
                            const torch::Tensor& valid);

 private:
  ModelConfig config_;
  torch::nn::Linear lane_linear_{nullptr};            // Linear(80, H)
  torch::nn::LayerNorm lane_norm_{nullptr};           // LN(H)
  torch::nn::MultiheadAttention attention_{nullptr};  // MHCA(H, 8)
  torch::nn::Linear gate_{nullptr};                   // MLP(H, {1})
};
TORCH_MODULE(TrafficRuleGuidance);

}  // namespace toi::model
