#include "model/folded_spatial.h"

#include <algorithm>
#include <cmath>

#include "model/cell_layout.h"
#include "model/fp32_ops.h"
#include "model/machine.h"

namespace toi::model {
namespace {

namespace F = torch::nn::functional;

double query_scaling(const torch::nn::MultiheadAttention& a) {
  return 1.0 / std::sqrt(static_cast<double>(a->options.embed_dim() / a->options.num_heads()));
}

// [R*R, V, E] heads' outputs -> [V, R*R*E] in the folded weights' (cell, channel) order (blocks
// of E contiguous values move; the OIE's own (channel, cell) order would transpose every object).
// A view when x lies object-major (bf16_attention's output).
torch::Tensor cell_major(const torch::Tensor& x) { return x.transpose(0, 1).reshape({x.size(1), -1}); }

// Scenes' rows [V, D] each -> [k V, D]: one copy each (LibTorch's cat took 0.7 ms for one 4 MB
// input), none for one scene.
torch::Tensor stacked_rows(const std::vector<torch::Tensor>& parts) {
  if (parts.size() == 1) return parts.front();
  const int64_t v = parts.front().size(0);
  torch::Tensor out = torch::empty({static_cast<int64_t>(parts.size()) * v, parts.front().size(1)});
  for (size_t k = 0; k < parts.size(); ++k) out.narrow(0, static_cast<int64_t>(k) * v, v).copy_(parts[k]);
  return out;
}

}  // namespace

torch::Tensor FoldedSpatialPath::product(PackedLinearCache& cache, bool memory_bound, const torch::Tensor& x,
                                         const torch::Tensor& w, const torch::Tensor& b) {
  // Object-major rows (bf16_attention's output): read as they lie, the result stored so too.
  if (x.dim() == 3 && !x.is_contiguous() && x.transpose(0, 1).is_contiguous())
    return product(cache, memory_bound, x.transpose(0, 1), w, b).transpose(0, 1);
  if (precision_ == LinearPrecision::kFp32) return F::linear(x, w, b);
  std::vector<int64_t> shape = x.sizes().vec();  // [..., K] -> [M, K] -> [..., N]
  shape.back() = w.size(0);
  const torch::Tensor rows = x.reshape({-1, x.size(-1)});
  const torch::Tensor y = memory_bound ? cache.memory_bound_linear(rows, w, b, memory_bound_precision(precision_))
                                       : cache.linear(rows, w, b, precision_);
  return x.scalar_type() == torch::kFloat ? y.view(shape) : y.view(shape).to(x.scalar_type());
}

torch::Tensor FoldedSpatialPath::scene_tokens(DriverIntentionSemanticsGuidanceImpl& disg,
                                              const torch::Tensor& semantic_maps, const torch::Tensor& yaw_rate) {
  if (precision_ == LinearPrecision::kFp32) return disg.scene_tokens(semantic_maps, yaw_rate);
  const auto conv = disg.projection();  // weight [2C, C, 1, 1]
  const torch::Tensor cells = semantic_maps.permute({0, 2, 3, 1});  // [B, h, w, C]
  const torch::Tensor fs = product(scene_projection_, false, cells, conv->weight.flatten(1), conv->bias);  // [B, h, w, 2C]
  return disg.guided_tokens(fs.permute({0, 3, 1, 2}), yaw_rate);  // f_s [B, 2C, h, w] -> [h*w, B, 2C]
}

bool FoldedSpatialPath::bf16_small_products() const {
  return precision_ != LinearPrecision::kFp32 && cpu_has_native_bf16();
}

void FoldedSpatialPath::refold(ObjectFeatureExtractorImpl& ofe, DriverIntentionSemanticsGuidanceImpl* disg,
                               ObjectImportanceEstimationImpl& oie) {
  torch::NoGradGuard no_grad;
  const auto sa = ofe.spatial_attention();
  const torch::Tensor& wu = oie.spatial_linear()->weight;  // [H, E*R*R]
  const auto dtype = wu.scalar_type();
  const int64_t e = sa->options.embed_dim(), h = wu.size(0), cells = wu.size(1) / e;
  const torch::Tensor w3 = wu.to(torch::kFloat).view({h, e, cells}).permute({0, 2, 1});  // [H, R*R, E]
  auto fold = [&](const torch::Tensor& wo) {  // W_u,c W_o for every cell c -> [H, R*R*E] (cell, channel)
    return torch::matmul(w3, wo.to(torch::kFloat)).reshape({h, cells * e});
  };
  const torch::Tensor wo_s = sa->out_proj->weight, bo_s = sa->out_proj->bias.to(torch::kFloat);
  torch::Tensor out_bias = bo_s;
  if (disg) {
    const auto da = disg->attention();
    const torch::Tensor wq = da->in_proj_weight.slice(0, 0, e).to(torch::kFloat);
    query_weight_ = wq.matmul(wo_s.to(torch::kFloat)).to(dtype);
    query_bias_ = (wq.matmul(bo_s) + da->in_proj_bias.slice(0, 0, e).to(torch::kFloat)).to(dtype);
    oie_weight_d_ = fold(da->out_proj->weight).to(dtype).contiguous();
    out_bias = out_bias + da->out_proj->bias.to(torch::kFloat);
  } else {
    oie_weight_d_ = torch::Tensor();
  }
  oie_weight_s_ = fold(wo_s).to(dtype).contiguous();
  oie_bias_ = (oie.spatial_linear()->bias.to(torch::kFloat) + w3.sum(1).matmul(out_bias)).to(dtype);
  ++folds_;
}

torch::Tensor FoldedSpatialPath::embedding(ObjectFeatureExtractorImpl& ofe, DriverIntentionSemanticsGuidanceImpl* disg,
                                           ObjectImportanceEstimationImpl& oie, const torch::Tensor& frame_roi_mean,
                                           const torch::Tensor& flow_roi_mean, const torch::Tensor& semantic_maps,
                                           const torch::Tensor& yaw_rate, const torch::Tensor& clip_index) {
  return embedding_from(disg, oie, cell_heads(ofe, disg, oie, frame_roi_mean, flow_roi_mean), semantic_maps, yaw_rate,
                        clip_index);
}

torch::Tensor FoldedSpatialPath::cell_heads(ObjectFeatureExtractorImpl& ofe, DriverIntentionSemanticsGuidanceImpl* disg,
                                            ObjectImportanceEstimationImpl& oie, const torch::Tensor& frame_roi_mean,
                                            const torch::Tensor& flow_roi_mean) {
  const auto sa = ofe.spatial_attention();
  TensorStamp stamp = tensor_stamp({&sa->out_proj->weight, &sa->out_proj->bias, &oie.spatial_linear()->weight,
                                     &oie.spatial_linear()->bias});
  if (disg) {
    const auto da = disg->attention();
    const TensorStamp d = tensor_stamp({&da->in_proj_weight, &da->in_proj_bias, &da->out_proj->weight, &da->out_proj->bias});
    stamp.insert(stamp.end(), d.begin(), d.end());
  }
  if (!oie_weight_s_.defined() || stamp != stamp_) {
    refold(ofe, disg, oie);
    stamp_ = std::move(stamp);
  }
  const torch::Tensor x = cells_first(frame_roi_mean, flow_roi_mean);  // [R*R, V, 2C]
  auto qkv = product(qkv_, false, x, sa->in_proj_weight, sa->in_proj_bias).chunk(3, -1);
  return attention_heads(sa, qkv[0], qkv[1], qkv[2], {}, bf16_small_products(), query_scaling(sa));  // [R*R, V, 2C]
}

torch::Tensor FoldedSpatialPath::embedding_from(DriverIntentionSemanticsGuidanceImpl* disg,
                                                ObjectImportanceEstimationImpl& oie, const torch::Tensor& a_s,
                                                const torch::Tensor& semantic_maps, const torch::Tensor& yaw_rate,
                                                const torch::Tensor& clip_index) {
  std::vector<torch::Tensor> tokens;
  if (disg) tokens.push_back(scene_tokens(*disg, semantic_maps, yaw_rate));
  return embeddings_from(disg, oie, a_s, tokens, clip_index).front();
}

std::vector<torch::Tensor> FoldedSpatialPath::embeddings_from(DriverIntentionSemanticsGuidanceImpl* disg,
                                                              ObjectImportanceEstimationImpl& oie, const torch::Tensor& a_s,
                                                              const std::vector<torch::Tensor>& scene_tokens,
                                                              const torch::Tensor& clip_index) {
  const torch::Tensor shared = product(oie_s_, true, cell_major(a_s), oie_weight_s_, oie_bias_);  // [V, H]: W_s a_s + b
  auto finish = [&](const torch::Tensor& x) { return torch::relu(layer_norm_fp32(oie.spatial_norm(), x)); };
  if (!disg) return {finish(shared)};
  const auto da = disg->attention();
  const torch::Tensor q = product(query_, false, a_s, query_weight_, query_bias_);  // scaled in attention_heads
  std::vector<torch::Tensor> a_d;  // per scene: [V, 2C*R*R]
  for (const auto& tokens : scene_tokens) {
    const int64_t e = da->options.embed_dim();  // the scene's keys and values, once per clip: 2 x [Lk, B, E]
    const auto kv = product(scene_kv_, false, tokens, da->in_proj_weight.slice(0, e), da->in_proj_bias.slice(0, e)).chunk(2, -1);
    a_d.push_back(cell_major(attention_heads(da, q, kv[0], kv[1], clip_index, bf16_small_products(), query_scaling(da))));
  }
  const int64_t v = a_s.size(1);
  const torch::Tensor guided = product(oie_d_, true, stacked_rows(a_d), oie_weight_d_, {});  // [k V, H]: one read of W_d
  std::vector<torch::Tensor> out;
  for (size_t k = 0; k < a_d.size(); ++k) out.push_back(finish(shared + guided.narrow(0, static_cast<int64_t>(k) * v, v)));
  return out;
}

}  // namespace toi::model
