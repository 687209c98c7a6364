#include "model/lstm.h"

#include <ATen/autocast_mode.h>

#include <cmath>
#include <cstring>
#include <string>

#include "model/avx512_math.h"
#include "model/machine.h"
#include "model/onednn_gemm.h"

// GCC 12's AVX-512 intrinsics start some results from _mm512_undefined_*(), which -Wuninitialized
// reports once they are inlined (GCC bug 105593): nothing here reads an undefined value.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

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

torch::Tensor LstmImpl::input_projection(const torch::Tensor& x, LinearPrecision precision) {
  if (torch::GradMode::is_enabled()) return torch::nn::functional::linear(x, w_ih_[0], b_ih_[0]);
  // Autocast would cast the 52 M weights of W_ih_l0 at every call (its cache lives only as long
  // as one autocast scope): the packed copy is made once, refreshed when the weight changes.
  c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::DispatchKey::AutocastCPU);
  std::vector<int64_t> shape = x.sizes().vec();  // [..., in] -> [M, in] -> [..., 4H]
  shape.back() = w_ih_[0].size(0);
  const torch::Tensor rows = x.reshape({-1, x.size(-1)});
  return w_ih0_packed_.memory_bound_linear(precision == LinearPrecision::kFp32 ? rows.to(torch::kFloat) : rows, w_ih_[0],
                                           b_ih_[0], precision)
      .to(torch::kFloat)
      .view(shape);
}

namespace {

// sigmoid and tanh on 16 lanes from exp16 (model/avx512_math.h); tanh x = 2 sigmoid(2x) - 1.
__attribute__((target("avx512f"))) inline __m512 sigmoid16(__m512 x) {
  const __m512 one = _mm512_set1_ps(1.0f);
  return _mm512_div_ps(one, _mm512_add_ps(one, exp16(_mm512_sub_ps(_mm512_setzero_ps(), x))));
}
__attribute__((target("avx512f"))) inline __m512 tanh16(__m512 x) {
  return _mm512_fmsub_ps(_mm512_set1_ps(2.0f), sigmoid16(_mm512_add_ps(x, x)), _mm512_set1_ps(1.0f));
}

// One step of the cell, one pass over the gates with AVX-512 (H a multiple of 16): 2.8 against
// 22 us a step at M = 10, H = 256, where LibTorch's ops on the gate blocks cost their dispatch.
__attribute__((target("avx512f"))) void lstm_cell_step_avx512(const float* gates, int64_t m, int64_t hidden, float* c,
                                                              float* h) {
  for (int64_t r = 0; r < m; ++r) {
    const float* g = gates + r * 4 * hidden;
    float* cr = c + r * hidden;
    float* hr = h + r * hidden;
    for (int64_t k = 0; k < hidden; k += 16) {
      const __m512 i = sigmoid16(_mm512_loadu_ps(g + k)), f = sigmoid16(_mm512_loadu_ps(g + hidden + k));
      const __m512 cand = tanh16(_mm512_loadu_ps(g + 2 * hidden + k)), o = sigmoid16(_mm512_loadu_ps(g + 3 * hidden + k));
      const __m512 cn = _mm512_fmadd_ps(f, _mm512_loadu_ps(cr + k), _mm512_mul_ps(i, cand));  // c = f c + i g
      _mm512_storeu_ps(cr + k, cn);
      _mm512_storeu_ps(hr + k, _mm512_mul_ps(o, tanh16(cn)));  // h = o tanh(c)
    }
  }
}

// One step of the cell in place: gates [M, 4H] (i, f, g, o; input and recurrent parts summed)
// -> c, h [M, H]. With AVX-512 one fused pass; elsewhere the transcendental functions run as
// LibTorch's vectorised ops on whole blocks, the products and sums in plain loops.
void lstm_cell_step(torch::Tensor& gates, int64_t hidden, torch::Tensor& c, torch::Tensor& h) {
  const int64_t m = gates.size(0);
  static const bool avx512 = cpu_has_flag("avx512f");
  if (avx512 && hidden % 16 == 0)
    return lstm_cell_step_avx512(gates.data_ptr<float>(), m, hidden, c.data_ptr<float>(), h.data_ptr<float>());
  gates.narrow(1, 0, 2 * hidden).sigmoid_();
  gates.narrow(1, 2 * hidden, hidden).tanh_();
  gates.narrow(1, 3 * hidden, hidden).sigmoid_();
  const float* g = gates.data_ptr<float>();
  float* cp = c.data_ptr<float>();
  for (int64_t r = 0; r < m; ++r) {
    const float* gr = g + r * 4 * hidden;
    float* cr = cp + r * hidden;
    for (int64_t k = 0; k < hidden; ++k) cr[k] = gr[hidden + k] * cr[k] + gr[k] * gr[2 * hidden + k];
  }
  torch::tanh_out(h, c);
  float* hp = h.data_ptr<float>();
  for (int64_t r = 0; r < m; ++r) {
    const float* o = g + r * 4 * hidden + 3 * hidden;
    float* hr = hp + r * hidden;
    for (int64_t k = 0; k < hidden; ++k) hr[k] *= o[k];
  }
}

}  // namespace

torch::Tensor LstmImpl::forward_projected(const torch::Tensor& projection) {
  const bool fused = !torch::GradMode::is_enabled() && projection.scalar_type() == torch::kFloat &&
                     projection.device().is_cpu() && gemm_backend() == GemmBackend::kOneDnn &&
                     !at::autocast::is_cpu_enabled();
  return fused ? forward_fused(projection) : forward_ops(projection);
}

torch::Tensor LstmImpl::forward_fused(const torch::Tensor& projection) {
  const int64_t m = projection.size(0), steps = projection.size(1);
  const auto layers = static_cast<size_t>(layers_);
  if (w_hh_packed_.size() != layers) w_hh_packed_.resize(layers);
  if (w_ih_packed_.size() != layers) w_ih_packed_.resize(layers);
  torch::Tensor input = projection.contiguous();  // [M, T, 4H] input part of the gates
  torch::Tensor h;
  for (size_t k = 0; k < layers; ++k) {
    h = torch::zeros({m, hidden_});
    torch::Tensor c = torch::zeros({m, hidden_});
    torch::Tensor outputs = k + 1 < layers ? torch::empty({m, steps, hidden_}) : torch::Tensor();
    if (recurrent_ == LinearPrecision::kBf16 && few_row_bf16_available() && hidden_ % 16 == 0) {
      recurrence_bf16(k, input, h, c, outputs);
    } else {
      for (int64_t t = 0; t < steps; ++t) {
        torch::Tensor gates = w_hh_packed_[k].linear(h, w_hh_[k], b_hh_[k], recurrent_).add_(input.select(1, t));
        lstm_cell_step(gates, hidden_, c, h);
        if (outputs.defined()) outputs.select(1, t).copy_(h);
      }
    }
    if (outputs.defined())  // [M, T, H] -> [M, T, 4H]
      input = w_ih_packed_[k + 1].linear(outputs.view({m * steps, hidden_}), w_ih_[k + 1], b_ih_[k + 1], recurrent_)
                  .view({m, steps, -1});
  }
  return h;
}

const FewRowBf16Weights& LstmImpl::recurrent_bf16_weights(size_t layer) {
  if (w_hh_bf16_.size() != static_cast<size_t>(layers_)) w_hh_bf16_.resize(static_cast<size_t>(layers_));
  Bf16Recurrent& r = w_hh_bf16_[layer];
  TensorStamp stamp = tensor_stamp({&w_hh_[layer]});
  if (!r.weights.pairs.defined() || stamp != r.stamp) {
    r.weights = pack_few_row_bf16(w_hh_[layer]);
    r.stamp = std::move(stamp);
  }
  return r.weights;
}

void LstmImpl::recurrence_bf16(size_t layer, const torch::Tensor& input, torch::Tensor& h, torch::Tensor& c,
                               torch::Tensor& outputs) {
  const int64_t m = input.size(0), steps = input.size(1), gates_n = 4 * hidden_;
  const FewRowBf16Weights& w = recurrent_bf16_weights(layer);
  const torch::Tensor bias = b_hh_[layer].to(torch::kFloat).contiguous();
  torch::Tensor gates = torch::empty({kFewBf16Rows, gates_n});
  const float* in = input.data_ptr<float>();  // [M, T, 4H] contiguous
  for (int64_t r0 = 0; r0 < m; r0 += kFewBf16Rows) {  // rows recur independently: blocks of rows
    const int64_t rows = std::min(kFewBf16Rows, m - r0);
    torch::Tensor hr = h.narrow(0, r0, rows), cr = c.narrow(0, r0, rows), g = gates.narrow(0, 0, rows);
    for (int64_t t = 0; t < steps; ++t) {
      // gates = bf16(h) bf16(W_hh)^T + b_hh + the input part of step t
      few_row_bf16_product(hr.data_ptr<float>(), rows, hidden_, w, bias.data_ptr<float>(), in + (r0 * steps + t) * gates_n,
                           steps * gates_n, g.data_ptr<float>(), gates_n);
      lstm_cell_step(g, hidden_, cr, hr);
      if (!outputs.defined()) continue;
      float* o = outputs.data_ptr<float>() + (r0 * steps + t) * hidden_;  // [M, T, H] contiguous
      for (int64_t r = 0; r < rows; ++r)
        std::memcpy(o + r * steps * hidden_, hr.data_ptr<float>() + r * hidden_, sizeof(float) * hidden_);
    }
  }
}

torch::Tensor LstmImpl::forward_ops(const torch::Tensor& projection) {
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

#pragma GCC diagnostic pop
