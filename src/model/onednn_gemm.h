#pragma once
// fp32 matrix products through oneDNN's AVX-512 GEMM instead of the system BLAS.
//
// Why: LibTorch 1.13 sends every fp32 matrix product (Linear, attention projections, the LSTM
// gates, and their gradients) to the system BLAS, OpenBLAS, which this machine pins to its
// Haswell (AVX2) kernels (OPENBLAS_CORETYPE=Haswell): 110-140 GFLOP/s, against about 400 GFLOP/s
// that the same cores reach in oneDNN's AVX-512 code (the library LibTorch already uses for its
// convolutions). Measured on the model's shapes, see docs/model.md.
//
// How: `set_gemm_backend(GemmBackend::kOneDnn)` registers process-wide kernels for aten::mm and
// aten::addmm on the CPU dispatch key. They call dnnl_sgemm for fp32 operands with a unit stride
// in one dimension and hand everything else (other dtypes, odd strides, empty sizes) to
// LibTorch's own CPU kernels (at::cpu::mm / at::cpu::addmm), which `kBlas` restores for all
// calls. Autograd sits above the CPU key, so backward products take the same route. Results
// differ from OpenBLAS by float rounding only (about 1e-6 relative).
//
// `PackedLinear` goes further for inference: a oneDNN matmul primitive with the weight reordered
// once into the primitive's blocked layout (for the 52 M-weight LSTM input projection, whose
// 80 rows make plain GEMM spend its time packing the weight).
#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <string>

#include "model/tensor_stamp.h"

namespace toi::model {

enum class GemmBackend { kBlas, kOneDnn };

// Process-wide; thread-safe; the first kOneDnn call registers the kernels (once).
void set_gemm_backend(GemmBackend backend);
GemmBackend gemm_backend();
// "onednn" | "blas" (ModelConfig::gemm); throws toi::Error otherwise.
GemmBackend parse_gemm_backend(const std::string& name);
// Products computed by oneDNN so far (mm and addmm calls, for tests and diagnostics).
int64_t onednn_gemm_calls();

// y [M, N] = x [M, K] weight[N, K]^T + bias [N], fp32, no autograd (inference only).
class PackedLinear {
 public:
  PackedLinear(const torch::Tensor& weight, const torch::Tensor& bias);  // copies and reorders weight
  ~PackedLinear();
  PackedLinear(const PackedLinear&) = delete;
  PackedLinear& operator=(const PackedLinear&) = delete;
  torch::Tensor forward(const torch::Tensor& x) const;  // x: [M, K] fp32 (any M) -> [M, N] fp32
  int64_t in_features() const { return in_; }
  int64_t out_features() const { return out_; }

 private:
  struct State;
  std::unique_ptr<State> state_;
  int64_t in_ = 0, out_ = 0;
};

// A PackedLinear of (weight, bias) rebuilt whenever either changes (tensor_stamp).
class PackedLinearCache {
 public:
  // x: [M, K] -> [M, N]; fp32 inference with oneDNN; LibTorch's linear otherwise.
  torch::Tensor linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias);

 private:
  std::shared_ptr<PackedLinear> packed_;
  TensorStamp stamp_;  // of (weight, bias) when packed_ was made
};

}  // namespace toi::model
