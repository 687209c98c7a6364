#include "model/few_row_bf16.h"

#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "model/machine.h"

// GCC 12's AVX-512 intrinsics start some results from _mm512_undefined_*(), which -Wuninitialized
// reports once they are inlined (GCC bug 105593): nothing here reads an undefined value.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#define TOI_FEW_BF16_KERNEL __attribute__((target("avx512f,avx512bw,avx512bf16")))

namespace toi::model {
namespace few_bf16 {  // named: the unity build merges anonymous namespaces

constexpr int64_t kBlock = 16;

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

// x rows -> bf16 pairs [m][pairs] (zero past k), rounded to nearest even.
TOI_FEW_BF16_KERNEL void rows_to_pairs(const float* x, int64_t m, int64_t x_stride, int64_t k, uint32_t* out, int64_t pairs) {
  for (int64_t r = 0; r < m; ++r) {
    uint16_t* dst = reinterpret_cast<uint16_t*>(out + r * pairs);
    const float* src = x + r * x_stride;
    int64_t i = 0;
    for (; i + 16 <= k; i += 16)
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + i),
                          reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(_mm512_loadu_ps(src + i))));
    if (i < k) {
      const __mmask16 mask = static_cast<__mmask16>((1u << (k - i)) - 1);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + i),
                          reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(_mm512_maskz_loadu_ps(mask, src + i))));
    }
    for (int64_t j = k; j < 2 * pairs; ++j) dst[j] = 0;
  }
}

// Blocks b .. b + B of 16 outputs for M rows: sum over the pairs in order, then + bias + add.
// With B = 2 each row's broadcast feeds two vdpbf16ps and 2 M sums are in flight, enough to
// cover the instruction's latency at 10 rows (an LSTM step of 10 rows: 26 us with one block a
// pass, 23 with two, cell and copies included).
template <int M, int B>
TOI_FEW_BF16_KERNEL void block(const uint32_t* xp, int64_t pairs, const uint32_t* w, const float* bias, const float* add,
                               int64_t add_stride, float* out, int64_t out_stride, const __mmask16* mask) {
  __m512 sum[B][M];
#pragma GCC unroll 16
  for (int r = 0; r < M; ++r)
#pragma GCC unroll 2
    for (int j = 0; j < B; ++j) sum[j][r] = _mm512_setzero_ps();
  for (int64_t i = 0; i < pairs; ++i) {
    __m512bh wv[B];
#pragma GCC unroll 2
    for (int j = 0; j < B; ++j) wv[j] = reinterpret_cast<__m512bh>(_mm512_load_si512(w + (j * pairs + i) * kBlock));
#pragma GCC unroll 16
    for (int r = 0; r < M; ++r) {
      const __m512bh xv = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(xp[r * pairs + i])));
#pragma GCC unroll 2
      for (int j = 0; j < B; ++j) sum[j][r] = _mm512_dpbf16_ps(sum[j][r], xv, wv[j]);
    }
  }
#pragma GCC unroll 2
  for (int j = 0; j < B; ++j) {
    const __m512 b = _mm512_maskz_loadu_ps(mask[j], bias + j * kBlock);
#pragma GCC unroll 16
    for (int r = 0; r < M; ++r) {
      __m512 y = _mm512_add_ps(sum[j][r], b);
      if (add) y = _mm512_add_ps(y, _mm512_maskz_loadu_ps(mask[j], add + r * add_stride + j * kBlock));
      _mm512_mask_storeu_ps(out + r * out_stride + j * kBlock, mask[j], y);
    }
  }
}

using BlockFn = void (*)(const uint32_t*, int64_t, const uint32_t*, const float*, const float*, int64_t, float*, int64_t,
                         const __mmask16*);

template <int B, int... Ms>
BlockFn block_for(int64_t m, std::integer_sequence<int, Ms...>) {
  static constexpr BlockFn fns[] = {&block<Ms + 1, B>...};
  return fns[m - 1];
}

}  // namespace few_bf16

bool few_row_bf16_available() { return cpu_has_avx512bw() && cpu_has_flag("avx512_bf16"); }

FewRowBf16Weights pack_few_row_bf16(const torch::Tensor& weights) {
  if (weights.dim() != 2 || !weights.is_floating_point())
    throw Error("pack_few_row_bf16: expected floating-point weights [N, K]");
  FewRowBf16Weights out;
  out.out = weights.size(0);
  out.in = weights.size(1);
  const int64_t blocks = few_bf16::ceil_div(out.out, few_bf16::kBlock), pairs = few_bf16::ceil_div(out.in, 2);
  const torch::Tensor w = weights.detach().to(torch::kBFloat16).contiguous();  // LibTorch's rounding
  torch::Tensor storage = torch::zeros({blocks * pairs * few_bf16::kBlock + 15}, torch::kInt);  // + 60 bytes: align to 64
  const auto offset = static_cast<int64_t>((64 - reinterpret_cast<uintptr_t>(storage.data_ptr()) % 64) % 64) / 4;
  out.pairs = storage.narrow(0, offset, blocks * pairs * few_bf16::kBlock);
  auto* dst = reinterpret_cast<uint16_t*>(out.pairs.data_ptr<int32_t>());
  const auto* src = reinterpret_cast<const uint16_t*>(w.data_ptr<at::BFloat16>());
  for (int64_t n = 0; n < out.out; ++n)
    for (int64_t k = 0; k < out.in; ++k)
      dst[2 * (((n / few_bf16::kBlock) * pairs + k / 2) * few_bf16::kBlock + n % few_bf16::kBlock) + k % 2] = src[n * out.in + k];
  return out;
}

void few_row_bf16_product(const float* x, int64_t m, int64_t x_stride, const FewRowBf16Weights& w, const float* bias,
                          const float* add, int64_t add_stride, float* out, int64_t out_stride) {
  if (!few_row_bf16_available()) throw Error("few_row_bf16_product: this CPU has no AVX-512 BF16");
  if (m < 1 || m > kFewBf16Rows)
    throw Error("few_row_bf16_product: expected 1.." + std::to_string(kFewBf16Rows) + " rows, got " + std::to_string(m));
  const int64_t pairs = few_bf16::ceil_div(w.in, 2), blocks = few_bf16::ceil_div(w.out, few_bf16::kBlock);
  alignas(64) uint32_t xp[kFewBf16Rows * 512];
  std::vector<uint32_t> heap;
  uint32_t* rows = xp;
  if (m * pairs > static_cast<int64_t>(sizeof xp / sizeof xp[0])) {
    heap.resize(static_cast<size_t>(m * pairs));
    rows = heap.data();
  }
  few_bf16::rows_to_pairs(x, m, x_stride, w.in, rows, pairs);
  const few_bf16::BlockFn two = few_bf16::block_for<2>(m, std::make_integer_sequence<int, kFewBf16Rows>{});
  const few_bf16::BlockFn one = few_bf16::block_for<1>(m, std::make_integer_sequence<int, kFewBf16Rows>{});
  const auto* wp = reinterpret_cast<const uint32_t*>(w.pairs.data_ptr<int32_t>());
  for (int64_t b = 0; b < blocks;) {
    const int64_t span = b + 1 < blocks ? 2 : 1;  // blocks this pass
    __mmask16 mask[2];
    for (int64_t j = 0; j < span; ++j) {
      const int64_t n = std::min(few_bf16::kBlock, w.out - (b + j) * few_bf16::kBlock);
      mask[j] = n == few_bf16::kBlock ? __mmask16(0xFFFF) : static_cast<__mmask16>((1u << n) - 1);
    }
    const int64_t n0 = b * few_bf16::kBlock;
    (span == 2 ? two : one)(rows, pairs, wp + b * pairs * few_bf16::kBlock, bias + n0, add ? add + n0 : nullptr, add_stride,
                            out + n0, out_stride, mask);
    b += span;
  }
}

}  // namespace toi::model

#undef TOI_FEW_BF16_KERNEL
#pragma GCC diagnostic pop
