#pragma once
// Layers that always run in fp32, also inside a bf16 autocast scope or on a bf16 copy of the
// network, because LibTorch 1.13's CPU kernels refuse bf16 there:
//  - layer_norm: CPU autocast passes bf16 activations unchanged to a kernel that wants them in
//    the fp32 dtype of its weight ("expected scalar type BFloat16 but found Float");
//  - attention with a key padding mask: masked_fill is not implemented for bf16 on CPU.
// Normalisation in fp32 is also what autocast does on CUDA; the masked attentions are the small
// ones (across the N objects of a clip), the large unmasked ones keep running in bf16.
// With fp32 weights and inputs both are exactly the LibTorch modules' own computation.
#include <ATen/autocast_mode.h>
#include <torch/torch.h>

namespace toi::model {

// x: [..., D] any floating dtype -> [..., D] fp32 (weights of any dtype).
inline torch::Tensor layer_norm_fp32(torch::nn::LayerNorm norm, const torch::Tensor& x) {
  const auto& o = norm->options;
  return torch::layer_norm(x.to(torch::kFloat), o.normalized_shape(), norm->weight.to(torch::kFloat),
                           norm->bias.to(torch::kFloat), o.eps());
}

// q: [Lq, B, E], k / v: [Lk, B, E] any floating dtype; key_padding_mask: [B, Lk] bool (true =
// ignore) -> [Lq, B, E] fp32, with autocast off (weights of any dtype).
inline torch::Tensor masked_attention_fp32(torch::nn::MultiheadAttention attention, const torch::Tensor& q,
                                           const torch::Tensor& k, const torch::Tensor& v,
                                           const torch::Tensor& key_padding_mask) {
  c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::DispatchKey::AutocastCPU);
  const auto f = [](const torch::Tensor& t) { return t.defined() ? t.to(torch::kFloat) : t; };
  const auto& o = attention->options;
  return std::get<0>(torch::nn::functional::detail::multi_head_attention_forward(
      f(q), f(k), f(v), o.embed_dim(), o.num_heads(), f(attention->in_proj_weight), f(attention->in_proj_bias),
      f(attention->bias_k), f(attention->bias_v), o.add_zero_attn(), o.dropout(),
      f(attention->out_proj->weight), f(attention->out_proj->bias), attention->is_training(), key_padding_mask,
      /*need_weights=*/false));
}

}  // namespace toi::model
