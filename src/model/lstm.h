#pragma once
// A multi-layer LSTM with torch.nn.LSTM's parameter names and gate order (i, f, g, o):
// weight_ih_l{k} [4H, in_k], weight_hh_l{k} [4H, H], bias_ih_l{k} [4H], bias_hh_l{k} [4H].
// Written here (not torch::nn::LSTM) so that the layer-1 input projection W_ih_l0 x_t + b_ih_l0,
// by far the largest product of the model (51,200 -> 1,024), can be computed per frame and
// cached by the streaming estimator; the recurrence then runs on the cached projections.
#include <torch/torch.h>

#include "model/few_row_bf16.h"
#include "model/packed_linear.h"
#include "model/tensor_stamp.h"

namespace toi::model {

class LstmImpl : public torch::nn::Module {
 public:
  LstmImpl(int64_t input_size, int64_t hidden_size, int64_t num_layers);

  // x: [K, in] -> [K, 4H] fp32 = x W_ih_l0^T + b_ih_l0 (any leading shape [..., in] -> [..., 4H]).
  // Without grad (inference) it multiplies with a packed copy of W_ih_l0 in `precision`
  // (model/packed_linear.h memory_bound_linear: kInt8 in chunks of the few-row kernel's rows;
  // kFp32 packs only on the oneDNN backend); with grad, LibTorch's linear (autocast applies).
  torch::Tensor input_projection(const torch::Tensor& x, LinearPrecision precision = LinearPrecision::kFp32);
  // projection: [M, T, 4H] layer-1 input projections -> hidden state of the last layer at the
  // last step [M, H] (zero initial state). fp32 inference on the oneDNN backend runs each step
  // as one packed product and one fused cell loop (forward_fused); otherwise LibTorch's ops.
  torch::Tensor forward_projected(const torch::Tensor& projection);
  // The precision of forward_fused's products (the recurrent W_hh h and the upper layers' input
  // projections): kFp32 (the default) or kBf16 (a CPU with native bf16; gates, cell state and
  // sums stay fp32). At M = 10 a step's product takes 15 us in bf16 against 48 in fp32.
  void set_recurrent_precision(LinearPrecision p) { recurrent_ = p; }
  LinearPrecision recurrent_precision() const { return recurrent_; }
  // x: [M, T, in] -> [M, H]; == forward_projected(input_projection(x)).
  torch::Tensor forward(const torch::Tensor& x);

  int64_t hidden_size() const { return hidden_; }
  int64_t input_size() const { return input_; }

 private:
  int64_t input_, hidden_, layers_;
  std::vector<torch::Tensor> w_ih_, w_hh_, b_ih_, b_hh_;
  torch::Tensor forward_fused(const torch::Tensor& projection);
  // forward_fused's steps of one layer with recurrent_ kBf16 on an AVX-512 BF16 CPU: each step one
  // few-row bf16 product (model/few_row_bf16.h: bias and the step's input part added in its pass)
  // and one cell pass, in blocks of kFewBf16Rows rows. input [M, T, 4H] contiguous; h, c [M, H]
  // updated in place; outputs [M, T, H] (undefined for the last layer) gets every step's h.
  void recurrence_bf16(size_t layer, const torch::Tensor& input, torch::Tensor& h, torch::Tensor& c,
                       torch::Tensor& outputs);
  const FewRowBf16Weights& recurrent_bf16_weights(size_t layer);  // packed, refreshed when W_hh changes
  torch::Tensor forward_ops(const torch::Tensor& projection);

  PackedLinearCache w_ih0_packed_;               // inference
  std::vector<PackedLinearCache> w_hh_packed_;  // per layer, fused inference steps
  std::vector<PackedLinearCache> w_ih_packed_;  // per layer (from the second), fused inference
  struct Bf16Recurrent {
    FewRowBf16Weights weights;
    TensorStamp stamp;
  };
  std::vector<Bf16Recurrent> w_hh_bf16_;  // per layer, recurrence_bf16
  LinearPrecision recurrent_ = LinearPrecision::kFp32;
};
TORCH_MODULE(Lstm);

}  // namespace toi::model
