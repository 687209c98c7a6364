#pragma once
// A multi-layer LSTM with torch.nn.LSTM's parameter names and gate order (i, f, g, o):
// weight_ih_l{k} [4H, in_k], weight_hh_l{k} [4H, H], bias_ih_l{k} [4H], bias_hh_l{k} [4H].
// Written here (not torch::nn::LSTM) so that the layer-1 input projection W_ih_l0 x_t + b_ih_l0,
// by far the largest product of the model (51,200 -> 1,024), can be computed per frame and
// cached by the streaming estimator; the recurrence then runs on the cached projections.
#include <torch/torch.h>

#include "model/onednn_gemm.h"
#include "model/tensor_stamp.h"

namespace toi::model {

class LstmImpl : public torch::nn::Module {
 public:
  LstmImpl(int64_t input_size, int64_t hidden_size, int64_t num_layers);

  // x: [K, in] -> [K, 4H] = x W_ih_l0^T + b_ih_l0 (any leading shape [..., in] -> [..., 4H]).
  // Without grad (inference) it multiplies with a cached copy of W_ih_l0: under bf16 autocast
  // a bf16 copy (returns bf16), in fp32 with the oneDNN backend a PackedLinear.
  torch::Tensor input_projection(const torch::Tensor& x);
  // projection: [M, T, 4H] layer-1 input projections -> hidden state of the last layer at the
  // last step [M, H] (zero initial state).
  torch::Tensor forward_projected(const torch::Tensor& projection);
  // x: [M, T, in] -> [M, H]; == forward_projected(input_projection(x)).
  torch::Tensor forward(const torch::Tensor& x);

  int64_t hidden_size() const { return hidden_; }
  int64_t input_size() const { return input_; }

 private:
  int64_t input_, hidden_, layers_;
  std::vector<torch::Tensor> w_ih_, w_hh_, b_ih_, b_hh_;
  // bf16 copies of W_ih_l0 / b_ih_l0 for inference, with the stamp of the tensors they copy.
  torch::Tensor w_ih0_bf16_, b_ih0_bf16_;
  TensorStamp w_ih0_bf16_stamp_;
  PackedLinearCache w_ih0_packed_;  // fp32 inference with the oneDNN GEMM backend
};
TORCH_MODULE(Lstm);

}  // namespace toi::model
