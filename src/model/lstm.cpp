#include "model/lstm.h"

#include <ATen/autocast_mode.h>

#include <cmath>
#include <string>

namespace toi::model {

LstmImpl::LstmImpl(int64_t input_size, int64_t hidden_size, int64_t num_layers)
    : input_(input_size), hidden_(hidden_size), layers_(num_layers) {
  // torch.nn.LSTM's init: every weight and bias uniform(-1/sqrt(H), 1/sqrt(H)).
  const double bound = 1.0 / std::sqrt(static_cast<double>(hidden_size));
  for (int64_t k = 0; k < num_layers; ++k) {
    const int64_t in = k == 0 ? input_size : hidden_size;
    const std::string s = std::to_string(k);
    w_ih_.push_back(register_parameter("weight_ih_l" + s, torch::empty({4 * hidden_size, in})));
    w_hh_.push_back(register_parameter("weight_hh_l" + s, torch::empty({4 * hidden_size, hidden_size})));
    b_ih_.push_back(register_parameter("bias_ih_l" + s, torch::empty({4 * hidden_size})));
    b_hh_.push_back(register_parameter("bias_hh_l" + s, torch::empty({4 * hidden_size})));
  }
  torch::NoGradGuard no_grad;
  for (auto& p : parameters()) p.uniform_(-bound, bound);
}

torch::Tensor LstmImpl::input_projection(const torch::Tensor& x) {
  const bool bf16_inference = at::autocast::is_cpu_enabled() &&
                              at::autocast::get_autocast_cpu_dtype() == at::kBFloat16 &&
                              !torch::GradMode::is_enabled();
  if (!bf16_inference) {
    // [..., in] -> [M, in] -> [..., 4H]; the cache falls back to LibTorch's linear where packing
    // does not apply (gradients, the BLAS backend).
    std::vector<int64_t> shape = x.sizes().vec();
    shape.back() = w_ih_[0].size(0);
    return w_ih0_packed_.linear(x.reshape({-1, x.size(-1)}), w_ih_[0], b_ih_[0]).view(shape);
  }
  // Autocast would cast the 52 M weights of W_ih_l0 at every call (its cache lives only as long
  // as one autocast scope): keep one bf16 copy, refreshed when the weight changes.
  TensorStamp stamp = tensor_stamp({&w_ih_[0], &b_ih_[0]});
  if (!w_ih0_bf16_.defined() || stamp != w_ih0_bf16_stamp_) {
    w_ih0_bf16_ = w_ih_[0].to(at::kBFloat16);
    b_ih0_bf16_ = b_ih_[0].to(at::kBFloat16);
    w_ih0_bf16_stamp_ = std::move(stamp);
  }
  c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::DispatchKey::AutocastCPU);
  return torch::nn::functional::linear(x.to(at::kBFloat16), w_ih0_bf16_, b_ih0_bf16_);
}

torch::Tensor LstmImpl::forward_projected(const torch::Tensor& projection) {
  const int64_t m = projection.size(0), steps = projection.size(1);
  torch::Tensor layer_input_proj = projection;  // [M, T, 4H] input part of the gates
  torch::Tensor h;
  for (int64_t k = 0; k < layers_; ++k) {
    h = torch::zeros({m, hidden_}, projection.options());
    torch::Tensor c = torch::zeros({m, hidden_}, projection.options());
    std::vector<torch::Tensor> outputs;
    outputs.reserve(steps);
    for (int64_t t = 0; t < steps; ++t) {
      torch::Tensor gates = torch::addmm(layer_input_proj.select(1, t) + b_hh_[k], h, w_hh_[k].t());
      auto chunks = gates.chunk(4, 1);  // i, f, g, o
      torch::Tensor i = torch::sigmoid(chunks[0]), f = torch::sigmoid(chunks[1]);
      torch::Tensor g = torch::tanh(chunks[2]), o = torch::sigmoid(chunks[3]);
      c = f * c + i * g;
      h = o * torch::tanh(c);
      if (k + 1 < layers_) outputs.push_back(h);
    }
    if (k + 1 < layers_) {
      layer_input_proj = torch::nn::functional::linear(torch::stack(outputs, 1), w_ih_[k + 1], b_ih_[k + 1]);
    }
  }
  return h;
}

torch::Tensor LstmImpl::forward(const torch::Tensor& x) { return forward_projected(input_projection(x)); }

}  // namespace toi::model
