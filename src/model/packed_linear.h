#pragma once
// Inference-only linear layers whose weight oneDNN reorders once into its own blocked layout, in
// three precisions. What each is for, measured on the model's shapes (docs/inference.md):
//
//   kFp32  oneDNN matmul, any row count (the 52 M-weight LSTM input projection, whose 80 rows
//          made plain GEMM spend its time packing the weight).
//   kBf16  oneDNN inner product on bf16 weights and activations, fp32 out. Products with few
//          rows (a new frame's 10 objects) read every weight once per call: bf16 halves the
//          bytes. Needs a CPU with native bf16 (model/machine.h cpu_has_native_bf16).
//   kInt8  oneDNN inner product on s8 weights, one scale per output (max |w_n| / 127), and u8
//          activations quantised per call from their own range (dynamic quantisation: no
//          calibration file): over [0, max] when the input has no negative value, else over
//          [-max, max] around a zero point (128; the zero point's share of each output, zero x
//          the weight row's sum, is taken off through the bias). Without VNNI
//          (int8_full_range() false) the u8 values keep to 7 bits, as the int8 backbones do: the
//          16-bit pair sums of vpmaddubsw saturate above 2 x 127 x 127. Calls of at most
//          kFewRows rows on a CPU with AVX-512 VNNI run toi's own kernel (model/few_row_int8.h):
//          the same quantisation, read at the memory's speed; memory-bound products run it in
//          chunks of kFewRows rows for any M (PackedLinearCache::memory_bound_linear).
//
// y [M, N] = x [M, K] weight [N, K]^T + bias [N] (bias optional), fp32 in and out, no autograd.
#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <string>

#include "model/few_row_int8.h"
#include "model/tensor_stamp.h"

namespace toi::model {

enum class LinearPrecision { kFp32, kBf16, kInt8 };
const char* linear_precision_name(LinearPrecision p);  // "fp32" | "bf16" | "int8"

class PackedLinear {
 public:
  // Copies (and converts or quantises) weight [N, K]; bias [N] or undefined.
  PackedLinear(const torch::Tensor& weight, const torch::Tensor& bias,
               LinearPrecision precision = LinearPrecision::kFp32);
  ~PackedLinear();
  PackedLinear(const PackedLinear&) = delete;
  PackedLinear& operator=(const PackedLinear&) = delete;
  // x: [M, K] (any M, any float dtype; a bf16 x saves the conversion of kBf16) -> [M, N] fp32.
  torch::Tensor forward(const torch::Tensor& x) const;
  int64_t in_features() const { return in_; }
  int64_t out_features() const { return out_; }
  LinearPrecision precision() const { return precision_; }

 private:
  torch::Tensor few_row_forward(const torch::Tensor& x) const;  // kInt8, <= kFewRows rows, VNNI
  struct State;
  std::unique_ptr<State> state_;
  int64_t in_ = 0, out_ = 0;
  LinearPrecision precision_;
};

// A PackedLinear of (weight, bias) rebuilt whenever either changes (tensor_stamp) or the
// precision asked for does.
class PackedLinearCache {
 public:
  // x: [M, K] -> [M, N] fp32. With kFp32 it packs only for fp32 inference on the oneDNN GEMM
  // backend and uses LibTorch's linear otherwise (gradients, the BLAS backend); kBf16 and kInt8
  // always pack (inference only: throws under grad mode).
  torch::Tensor linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                       LinearPrecision precision = LinearPrecision::kFp32);
  // linear() for a product bound by reading its weights (few rows for many weights: the LSTM
  // input projection, the OIE's). kInt8 where the few-row kernel is available runs it in chunks
  // of kFewRows rows, one read of the weights each, whatever M: oneDNN 2.6's int8 inner product
  // took 2-5x as long at every M from 20 to 1,024 on the LSTM projection (51,200 -> 1,024).
  torch::Tensor memory_bound_linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                    LinearPrecision precision);
  int64_t packs() const { return packs_; }  // times a PackedLinear was (re)built

 private:
  std::shared_ptr<PackedLinear> packed_;
  TensorStamp stamp_;  // of (weight, bias) when packed_ was made
  int64_t packs_ = 0;
};

// Whether a kInt8 call of `rows` rows runs the few-row VNNI kernel (model/few_row_int8.h): at most
// kFewRows rows, AVX-512 VNNI, and oneDNN not capped below it (int8_full_range). Such a call
// reads int8 weights at the memory's speed, faster than bf16 for the same few rows.
bool few_row_int8_applies(int64_t rows);

// The precision a memory-bound product asked for in kInt8 runs in, the same for every row count
// (so that one packed copy serves a new frame's 10 rows and a new track's 16 more): kInt8 with the
// few-row kernel (memory_bound_linear), else kBf16 on a native-bf16 CPU (half fp32's bytes, and
// oneDNN's int8 is slow at few rows), else kInt8. Other precisions are returned as they are.
LinearPrecision memory_bound_precision(LinearPrecision wanted);

// Quantises x (any shape, fp32) per tensor for PackedLinear's kInt8: u8 = round(x / scale) + zero
// over [0, levels] (levels 255, or 127 without full_range); zero = 0 when min(x) >= 0, else
// (levels + 1) / 2 with scale = max |x| / (zero - 1). x ~ (values - zero) * scale. For tests and
// for what the int8 products see.
struct QuantisedActivations {
  torch::Tensor values;  // kByte, x's shape, contiguous
  float scale = 1.0f;
  int zero = 0;
};
QuantisedActivations quantise_activations(const torch::Tensor& x, bool full_range);

}  // namespace toi::model
