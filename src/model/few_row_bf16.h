#pragma once
// fp32 rows times bf16 weights with AVX-512 BF16 (vdpbf16ps), for the LSTM recurrences of the
// reduced-precision heads: at M = 10 rows of H = 256 against W_hh [1024, 256], a step is 5.2 MFLOP,
// and oneDNN's inner product plus LibTorch's conversion, add and copy around it took 27.6 us a
// step on one thread (the two streams run side by side); with this kernel a whole step (product
// and cell) takes about 17 us, the product about 12.
//
// y [M, N] = bf16(x) [M, K] . bf16(W)^T + bias + add, sums in fp32: x is rounded to bf16 as
// LibTorch's .to(kBFloat16) rounds it (nearest even), the weights once when packed. Each 16
// outputs keep one accumulator per row over the K / 2 pairs in order. oneDNN's blocking may sum
// the same products in another order: the two are tested to agree within 1e-5 (at the LSTM's
// paper shapes the LSTM's output was equal to the bit).
//
// Layout: the weights in blocks of 16 outputs, [ceil(N/16)][ceil(K/2)][16] pairs (W[n][2i],
// W[n][2i+1]) as 32-bit lanes, the lower index in the low half; zeros past N and K.
// Standard library and LibTorch only.
#include <torch/torch.h>

#include <cstdint>

namespace toi::model {

inline constexpr int64_t kFewBf16Rows = 12;  // rows a pass keeps in registers

// Whether this CPU has AVX-512 F, BW and BF16 (the kernel is compiled for them whatever -march).
bool few_row_bf16_available();

struct FewRowBf16Weights {
  torch::Tensor pairs;  // kInt [ceil(N/16) * ceil(K/2) * 16], 64-byte aligned
  int64_t out = 0, in = 0;
};
// weights [N, K] floating point (rounded to bf16 here).
FewRowBf16Weights pack_few_row_bf16(const torch::Tensor& weights);

// out [m, N] (row stride out_stride) = x [m, K] (row stride x_stride) . W^T + bias [N] + add [m, N]
// (row stride add_stride; null: none), m in [1, kFewBf16Rows]. Single-threaded: the caller
// threads (the LSTM's two streams each take one thread). Requires few_row_bf16_available().
void few_row_bf16_product(const float* x, int64_t m, int64_t x_stride, const FewRowBf16Weights& w, const float* bias,
                          const float* add, int64_t add_stride, float* out, int64_t out_stride);

}  // namespace toi::model
