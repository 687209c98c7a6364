#pragma once
// fp32 matrix products through oneDNN's AVX-512 GEMM instead of the system BLAS.
//
// Why: LibTorch 1.13 sends every fp32 matrix product (Linear, attention projections, the LSTM
// gates, and their gradients) to the system BLAS, OpenBLAS, which this machine pins to its
// Haswell (AVX2) kernels (OPENBLAS_CORETYPE=Haswell): 110-140 GFLOP/s, against about 400 GFLOP/s
// that the same cores reach in oneDNN's AVX-512 code (the library LibTorch already uses for its
// convolutions). Measured on the model's shapes, see docs/model.md.
//
// How: `set_gemm_backend(GemmBackend::kOneDnn)` registers process-wide kernels for aten::mm,
// aten::addmm and aten::bmm (one single-threaded sgemm per batch entry, the entries split over
// the threads) on the CPU dispatch key. They call dnnl_sgemm for fp32 operands with a unit stride
// in one dimension and hand everything else (other dtypes, odd strides, empty sizes) to
// LibTorch's own CPU kernels (at::cpu::mm / addmm / bmm), which `kBlas` restores for all
// calls. Autograd sits above the CPU key, so backward products take the same route. Results
// differ from OpenBLAS by float rounding only (about 1e-6 relative).
//
// model/packed_linear.h goes further for inference: oneDNN primitives with the weight reordered
// once into their blocked layout, in fp32, bf16 or int8.
#include <torch/torch.h>

#include <cstdint>
#include <string>


namespace toi::model {

enum class GemmBackend { kBlas, kOneDnn };

// Process-wide; thread-safe; the first kOneDnn call registers the kernels (once).
void set_gemm_backend(GemmBackend backend);
GemmBackend gemm_backend();
// "onednn" | "blas" (ModelConfig::gemm); throws toi::Error otherwise.
GemmBackend parse_gemm_backend(const std::string& name);
// Products computed by oneDNN so far (mm and addmm calls, for tests and diagnostics).
int64_t onednn_gemm_calls();

}  // namespace toi::model
