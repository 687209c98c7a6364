#pragma once
// The spatial path of ImportanceNet at inference (eval mode, no grad recorded), with its linear
// maps folded together. Unfolded, every object pays three 100 x 1024 x 1024 products after the
// spatial attention: its output projection W_o^s, DISG's query projection W_q, DISG's output
// projection W_o^d, then the OIE Linear(2C*R*R, H) W_u. Since
//   f_os = W_o^s a_s + b_o^s                      (a_s: the spatial heads' outputs, [R*R, 2C])
//   f_ois = W_o^d a_d + b_o^d + f_os              (a_d: DISG's heads' outputs)
//   q_d = W_q f_os + b_q = (W_q W_o^s) a_s + (W_q b_o^s + b_q)
//   W_u vec(f_ois) = Σ_c (W_u,c W_o^d) a_d[c] + Σ_c (W_u,c W_o^s) a_s[c] + W_u vec(b_o^d + b_o^s)
// the folded path computes q_d with one product of the same size and u with one Linear over
// [a_d, a_s] (2 x 2C*R*R inputs), so that two 100 x 1024 x 1024 products an object disappear
// (at paper size 0.37 GFLOP an object, 3.7 GFLOP a frame at N = 10). The folded weights are
// computed in fp32 (stored in the weights' dtype) and cached until a weight changes.
// Results equal the unfolded path within fp32 rounding (tested to 1e-5).
#include <torch/torch.h>

#include <vector>

#include "model/estimation.h"
#include "model/guidance.h"
#include "model/object_features.h"
#include "model/packed_linear.h"
#include "model/tensor_stamp.h"

namespace toi::model {

class FoldedSpatialPath {
 public:
  // frame_roi_mean, flow_roi_mean: [V, C, R, R]; semantic_maps: [B, C, h, w]; yaw_rate: [B];
  // clip_index: [V] (disg null: no DISG) -> u [V, H] = oie.spatial_embedding(f_ois).
  torch::Tensor embedding(ObjectFeatureExtractorImpl& ofe, DriverIntentionSemanticsGuidanceImpl* disg,
                          ObjectImportanceEstimationImpl& oie, const torch::Tensor& frame_roi_mean,
                          const torch::Tensor& flow_roi_mean, const torch::Tensor& semantic_maps,
                          const torch::Tensor& yaw_rate, const torch::Tensor& clip_index);
  // embedding() in two steps, the first of which no guidance factor changes (the reasons'
  // passes share it): the spatial MHSA's heads over every object's cells, a_s [R*R, V, 2C]
  // (refolding first when the weights changed), then u [V, H] from a_s.
  torch::Tensor cell_heads(ObjectFeatureExtractorImpl& ofe, DriverIntentionSemanticsGuidanceImpl* disg,
                           ObjectImportanceEstimationImpl& oie, const torch::Tensor& frame_roi_mean,
                           const torch::Tensor& flow_roi_mean);
  torch::Tensor embedding_from(DriverIntentionSemanticsGuidanceImpl* disg, ObjectImportanceEstimationImpl& oie,
                               const torch::Tensor& a_s, const torch::Tensor& semantic_maps,
                               const torch::Tensor& yaw_rate, const torch::Tensor& clip_index);
  // u [V, H] for each of several scenes (DISG's scene tokens [h*w, B, 2C], e.g. with a guidance
  // factor off) from one a_s: W_s a_s once, the DISG part of every scene through one product.
  std::vector<torch::Tensor> embeddings_from(DriverIntentionSemanticsGuidanceImpl* disg,
                                             ObjectImportanceEstimationImpl& oie, const torch::Tensor& a_s,
                                             const std::vector<torch::Tensor>& scene_tokens,
                                             const torch::Tensor& clip_index);
  // DISG's scene tokens [h*w, B, 2C] from semantic_maps [B, C, h, w], its 1x1 projection (C ->
  // 2C over every cell) a product in this path's precision like the scene's keys and values.
  torch::Tensor scene_tokens(DriverIntentionSemanticsGuidanceImpl& disg, const torch::Tensor& semantic_maps,
                             const torch::Tensor& yaw_rate);
  int64_t folds() const { return folds_; }  // times the folded weights were (re)computed

  // The precision of the path's five large products (docs/inference.md "int8 heads"):
  //   kFp32  LibTorch's linear, as trained (the default);
  //   kInt8  the spatial MHSA's Q/K/V, DISG's folded query, scene projection and scene keys / values in int8 (dynamic activation
  //          ranges), the OIE's two products over 2C*R*R inputs, which read 26 M weights each for a
  //          few rows, as memory_bound_precision says (int8 with the few-row kernel, else bf16 on
  //          a native-bf16 CPU, else int8) for every row count;
  //   kBf16  all five in bf16.
  // With kInt8 or kBf16 on a CPU with native bf16, the two attentions' products read bf16 too
  // (fp32 sums and softmax; model/bf16_attention.h where the sizes allow, whose object-major
  // output the OIE's rows and DISG's query product read in place). Everything else (softmax,
  // LayerNorm) stays in the dtype it was.
  void set_precision(LinearPrecision p) { precision_ = p; }
  LinearPrecision precision() const { return precision_; }
  // Whether the heads' small products run in bf16: the two attentions' here, and the LSTM
  // recurrences' (ImportanceNet::set_heads_precision): kInt8 or kBf16 on a native-bf16 CPU.
  bool bf16_small_products() const;

 private:
  void refold(ObjectFeatureExtractorImpl& ofe, DriverIntentionSemanticsGuidanceImpl* disg,
              ObjectImportanceEstimationImpl& oie);

  torch::Tensor query_weight_, query_bias_;  // W_q W_o^s [2C, 2C], W_q b_o^s + b_q (with DISG)
  torch::Tensor oie_weight_d_, oie_weight_s_;  // [H, R*R*2C] each, (cell, channel) order: the OIE's weight over a_d (with DISG) and a_s
  torch::Tensor oie_bias_;
  TensorStamp stamp_;
  // y [.., N] = x [.., K] W^T + b through `cache` in the precision of that product, over x's rows
  // in the order they lie: x [L, V, K] stored object-major (bf16_attention's output, a transposed
  // view) gives y [L, V, N] stored so too, with no copy.
  torch::Tensor product(PackedLinearCache& cache, bool memory_bound, const torch::Tensor& x, const torch::Tensor& w,
                        const torch::Tensor& b);
  LinearPrecision precision_ = LinearPrecision::kFp32;
  PackedLinearCache qkv_, query_, scene_projection_, scene_kv_, oie_s_, oie_d_;
  int64_t folds_ = 0;
};

}  // namespace toi::model
