#include "model/guidance.h"
#include "model/fp32_ops.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "model/bf16_attention.h"
#include "model/object_features.h"
#include "model/onednn_engine.h"
#include "model/onednn_gemm.h"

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

namespace {

bool fused_attention_applies(const torch::nn::MultiheadAttention& attention, const torch::Tensor& q,
                             const torch::Tensor& k, const torch::Tensor& v) {
  const auto fp32_rows = [](const torch::Tensor& x) {
    return x.scalar_type() == torch::kFloat && x.dim() == 3 && x.stride(2) == 1 && x.device().is_cpu();
  };
  return !torch::GradMode::is_enabled() && (!attention->is_training() || attention->options.dropout() == 0.0) &&
         gemm_backend() == GemmBackend::kOneDnn && fp32_rows(q) && fp32_rows(k) && fp32_rows(v) &&
         k.sizes() == v.sizes() && q.size(0) > 0 && k.size(0) > 0;
}

// One oneDNN matmul: dst (fp32) = src x weights (both `type`: f32 or bf16), each given as
// (dims, strides) over the same batch dims.
void strided_matmul(dnnl::memory::data_type type, const void* src, const dnnl::memory::dims& src_dims,
                    const dnnl::memory::dims& src_strides, const void* weights, const dnnl::memory::dims& w_dims,
                    const dnnl::memory::dims& w_strides, float* dst, const dnnl::memory::dims& dst_dims,
                    const dnnl::memory::dims& dst_strides) {
  using dnnl::memory;
  dnnl::engine& engine = onednn_engine();
  const memory::desc sd(src_dims, type, src_strides), wd(w_dims, type, w_strides),
      dd(dst_dims, memory::data_type::f32, dst_strides);
  const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(sd, wd, dd), engine);  // oneDNN caches the primitive
  dnnl::stream stream(engine);
  dnnl::matmul(pd).execute(stream, {{DNNL_ARG_SRC, memory(sd, engine, const_cast<void*>(src))},
                                    {DNNL_ARG_WEIGHTS, memory(wd, engine, const_cast<void*>(weights))},
                                    {DNNL_ARG_DST, memory(dd, engine, dst)}});
  stream.wait();
}

// q, k, v of the fused path in the products' type: as they are (fp32), or converted to bf16
// once (each keeps its [L, B, E] shape, contiguous); P = softmax(S) likewise.
struct AttentionOperands {
  torch::Tensor q, k, v;
  dnnl::memory::data_type type;
  // scores [..., Lk] fp32, contiguous -> P = softmax over Lk in `type` (oneDNN's softmax: about
  // half LibTorch's time at these sizes, and it writes bf16 without a second pass).
  torch::Tensor probabilities(const torch::Tensor& scores) const {
    using dnnl::memory;
    const int64_t lk = scores.size(-1), rows = scores.numel() / lk;
    torch::Tensor p = torch::empty(scores.sizes(), type == memory::data_type::bf16 ? torch::kBFloat16 : torch::kFloat);
    dnnl::engine& engine = onednn_engine();
    const memory::desc sd({rows, lk}, memory::data_type::f32, memory::format_tag::ab), dd({rows, lk}, type, memory::format_tag::ab);
    const dnnl::softmax_v2_forward::primitive_desc pd(
        {dnnl::prop_kind::forward_inference, dnnl::algorithm::softmax_accurate, sd, dd, 1}, engine);
    dnnl::stream stream(engine);
    dnnl::softmax_v2_forward(pd).execute(stream, {{DNNL_ARG_SRC, memory(sd, engine, scores.data_ptr())},
                                                  {DNNL_ARG_DST, memory(dd, engine, p.data_ptr())}});
    stream.wait();
    return p;
  }
};

AttentionOperands attention_operands(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, bool bf16) {
  if (!bf16) return {q, k, v, dnnl::memory::data_type::f32};
  return {q.to(torch::kBFloat16), k.to(torch::kBFloat16), v.to(torch::kBFloat16), dnnl::memory::data_type::bf16};
}

const void* at_element(const torch::Tensor& x, int64_t offset) {
  return static_cast<const char*>(x.data_ptr()) + offset * x.element_size();
}

// The fast path of attention_heads for objects [o0, o1), as batched products over (object,
// head): S = Q K^T [.., Lq, Lk], P = softmax(S), O = P V, reading q, k and v in place through
// strides and writing O into out [Lq, V, E] (fp32). own: object o attends to k[:, o] (the spatial
// MHSA's cells); else every object of the range to k[:, 0] (one clip's scene).
void attend(int64_t heads, const AttentionOperands& x, bool own, int64_t o0, int64_t o1, torch::Tensor& out) {
  const torch::Tensor &q = x.q, &k = x.k, &v = x.v;
  const int64_t lq = q.size(0), n = o1 - o0, e = q.size(2), lk = k.size(0), hd = e / heads, total = out.size(1);
  const void* qp = at_element(q, o0 * q.stride(1));
  const void* kp = at_element(k, own ? o0 * k.stride(1) : 0);
  const void* vp = at_element(v, own ? o0 * v.stride(1) : 0);
  // A batch dimension of one object (own false) still needs a plain stride: oneDNN takes 0 for a
  // reference kernel hundreds of times slower.
  const int64_t ks = own ? k.stride(1) : heads * hd * lk, vs = own ? v.stride(1) : heads * hd * lk;
  torch::Tensor scores = torch::empty({n, heads, lq, lk});
  strided_matmul(x.type, qp, {n, heads, lq, hd}, {q.stride(1), hd, q.stride(0), 1}, kp, {n, heads, hd, lk},
                 {ks, hd, 1, k.stride(0)}, scores.data_ptr<float>(), {n, heads, lq, lk}, {heads * lq * lk, lq * lk, lk, 1});
  const torch::Tensor p = x.probabilities(scores);
  strided_matmul(x.type, p.data_ptr(), {n, heads, lq, lk}, {heads * lq * lk, lq * lk, lk, 1}, vp, {n, heads, lk, hd},
                 {vs, hd, v.stride(0), 1}, out.data_ptr<float>() + o0 * e, {n, heads, lq, hd}, {e, hd, total * e, 1});
}

torch::Tensor fused_attention_heads(int64_t heads, const AttentionOperands& x, const torch::Tensor& kv_index) {
  const torch::Tensor &q = x.q, &k = x.k, &v = x.v;
  const int64_t lq = q.size(0), n = q.size(1), e = q.size(2);
  torch::Tensor out = torch::empty({lq, n, e});
  if (!kv_index.defined()) {
    attend(heads, x, true, 0, n, out);
    return out;
  }
  const torch::Tensor idx = kv_index.to(torch::kLong).contiguous();
  const int64_t* source = idx.data_ptr<int64_t>();
  if (std::all_of(source, source + n, [&](int64_t b) { return b == source[0]; }) && q.stride(0) == n * q.stride(1)) {
    // One key set for all (a single clip): the (cell, object) rows of q are one strided matrix.
    const int64_t hd = e / heads, lk = k.size(0), rows = lq * n;
    const void* kp = at_element(k, source[0] * k.stride(1));
    const void* vp = at_element(v, source[0] * v.stride(1));
    torch::Tensor scores = torch::empty({heads, rows, lk});
    strided_matmul(x.type, q.data_ptr(), {heads, rows, hd}, {hd, q.stride(1), 1}, kp, {heads, hd, lk},
                   {hd, 1, k.stride(0)}, scores.data_ptr<float>(), {heads, rows, lk}, {rows * lk, lk, 1});
    const torch::Tensor p = x.probabilities(scores);
    strided_matmul(x.type, p.data_ptr(), {heads, rows, lk}, {rows * lk, lk, 1}, vp, {heads, lk, hd},
                   {hd, v.stride(0), 1}, out.data_ptr<float>(), {heads, rows, hd}, {hd, e, 1});
    return out;
  }
  for (int64_t o = 0; o < n; ++o)
    attend(heads, {q, k.narrow(1, source[o], 1), v.narrow(1, source[o], 1), x.type}, false, o, o + 1, out);
  return out;
}

}  // namespace

torch::Tensor attention_heads(torch::nn::MultiheadAttention attention, const torch::Tensor& q, const torch::Tensor& k,
                              const torch::Tensor& v, const torch::Tensor& kv_index, bool bf16, double q_scale) {
  namespace F = torch::nn::functional;
  const bool fused = fused_attention_applies(attention, q, k, v);
  const int64_t heads = attention->options.num_heads();
  if (fused && bf16 && bf16_attention_applies(q.size(2) / heads, k.size(0)))  // one pass per (object, head)
    return bf16_attention(heads, q, k, v, kv_index.defined() ? kv_index : torch::arange(q.size(1)), q_scale);
  if (q_scale != 1.0) return attention_heads(attention, q * q_scale, k, v, kv_index, bf16);
  if (fused) return fused_attention_heads(heads, attention_operands(q, k, v, bf16), kv_index);
  if (kv_index.defined()) return attention_heads(attention, q, k.index_select(1, kv_index), v.index_select(1, kv_index));
  const int64_t e = q.size(2), head_dim = e / heads;
  const int64_t lq = q.size(0), n = q.size(1);
  auto heads_first = [&](const torch::Tensor& x) {  // [L, V, E] -> [V*heads, L, hd]
    return x.contiguous().view({x.size(0), n * heads, head_dim}).transpose(0, 1);
  };
  torch::Tensor weights = F::softmax(torch::bmm(heads_first(q), heads_first(k).transpose(1, 2)), -1);
  weights = F::dropout(weights, F::DropoutFuncOptions().p(attention->options.dropout()).training(attention->is_training()));
  torch::Tensor out = torch::bmm(weights, heads_first(v));  // [V*heads, Lq, hd]
  return out.transpose(0, 1).contiguous().view({lq, n, e});
}

std::vector<torch::Tensor> scene_keys_values(torch::nn::MultiheadAttention attention, const torch::Tensor& kv) {
  const int64_t e = attention->options.embed_dim();
  return torch::nn::functional::linear(kv, attention->in_proj_weight.slice(0, e), attention->in_proj_bias.slice(0, e))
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
  const auto key_value = scene_keys_values(attention, kv);  // 2 x [Lk, B, E]
  torch::Tensor out = attention_heads(attention, query, key_value[0], key_value[1], clip_index);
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
  return guided_tokens(project_->forward(scene_maps), yaw_rate);  // f_s: [B, 2C, h, w]
}

torch::Tensor DriverIntentionSemanticsGuidanceImpl::guided_tokens(torch::Tensor fs, const torch::Tensor& yaw_rate) const {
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
