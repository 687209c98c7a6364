#include "model/few_row_int8.h"

#include <ATen/Parallel.h>
#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "model/machine.h"

namespace toi::model {
namespace {

constexpr int64_t kBlock = 16;     // outputs a block (int32 lanes of a zmm register)
constexpr int64_t kPairRows = 12;  // up to here two blocks share a pass: 2 M accumulators + 3 fit 32 registers
constexpr int64_t kAhead = 64;     // groups of 64 weight bytes prefetched ahead (4 KiB a block)

// Blocks b0 .. b0 + B of 16 outputs for M rows: acc[m][16 i + j] = sum_k x[m][k] w[16 (b0 + i) + j][k].
// Each row's 4 inputs are broadcast once for all B blocks; with B = 2 that halves the broadcasts,
// which bound the pass before the weights' reads did (10 rows: 29 -> 50 GB/s of weights).
template <int M, int B>
__attribute__((target("avx512f,avx512bw,avx512vnni"))) void block_product(const uint8_t* x, int64_t x_stride,
                                                                           const int8_t* w, int64_t groups,
                                                                           int32_t* acc, int64_t acc_stride) {
  __m512i sum[B][M];
#pragma GCC unroll 16
  for (int m = 0; m < M; ++m)
    for (int i = 0; i < B; ++i) sum[i][m] = _mm512_setzero_si512();
  for (int64_t g = 0; g < groups; ++g) {
    __m512i wv[B];  // 16 outputs x 4 inputs of each block
    for (int i = 0; i < B; ++i) {
      const int8_t* block = w + i * groups * 64;
      _mm_prefetch(reinterpret_cast<const char*>(block + std::min(g + kAhead, groups - 1) * 64), _MM_HINT_T0);
      wv[i] = _mm512_load_si512(block + g * 64);
    }
#pragma GCC unroll 16
    for (int m = 0; m < M; ++m) {
      int32_t four;  // x[m][4g .. 4g + 4)
      std::memcpy(&four, x + m * x_stride + g * 4, sizeof four);
      const __m512i xv = _mm512_set1_epi32(four);
      for (int i = 0; i < B; ++i) sum[i][m] = _mm512_dpbusd_epi32(sum[i][m], xv, wv[i]);
    }
  }
#pragma GCC unroll 16
  for (int m = 0; m < M; ++m)
    for (int i = 0; i < B; ++i) _mm512_storeu_si512(acc + m * acc_stride + i * kBlock, sum[i][m]);
}

using BlockFn = void (*)(const uint8_t*, int64_t, const int8_t*, int64_t, int32_t*, int64_t);

template <int B, int... Ms>
BlockFn block_for(int m, std::integer_sequence<int, Ms...>) {
  BlockFn fns[] = {&block_product<Ms + 1, B>...};
  return fns[m - 1];
}

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

}  // namespace

bool few_row_int8_available() {
  return cpu_has_avx512bw() && cpu_has_flag("avx512_vnni");
}

FewRowWeights pack_few_row_weights(const torch::Tensor& weights) {
  if (weights.dim() != 2 || weights.scalar_type() != torch::kChar || !weights.is_contiguous())
    throw Error("pack_few_row_weights: expected contiguous s8 weights [N, K]");
  FewRowWeights out;
  out.out = weights.size(0);
  out.in = weights.size(1);
  const int64_t blocks = ceil_div(out.out, kBlock), groups = ceil_div(out.in, 4);
  // 64 bytes of alignment: allocate 63 more and start at the first aligned byte.
  torch::Tensor storage = torch::zeros({blocks * groups * 64 + 63}, torch::kChar);
  const auto offset = static_cast<int64_t>((64 - reinterpret_cast<uintptr_t>(storage.data_ptr()) % 64) % 64);
  out.blocks = storage.narrow(0, offset, blocks * groups * 64);
  int8_t* dst = out.blocks.data_ptr<int8_t>();
  const int8_t* src = weights.data_ptr<int8_t>();
  for (int64_t n = 0; n < out.out; ++n)
    for (int64_t k = 0; k < out.in; ++k)
      dst[((n / kBlock) * groups + k / 4) * 64 + (n % kBlock) * 4 + k % 4] = src[n * out.in + k];
  return out;
}

torch::Tensor few_row_product(const torch::Tensor& x, const FewRowWeights& weights) {
  if (!few_row_int8_available()) throw Error("few_row_product: this CPU has no AVX-512 VNNI");
  if (x.dim() != 2 || x.scalar_type() != torch::kByte || x.size(1) != weights.in || x.size(0) < 1 ||
      x.size(0) > kFewRows)
    throw Error("few_row_product: expected u8 x [1.." + std::to_string(kFewRows) + ", " + std::to_string(weights.in) + "]");
  const int64_t m = x.size(0), groups = ceil_div(weights.in, 4), blocks = ceil_div(weights.out, kBlock);
  // Rows padded to whole groups of 4 inputs (the weights are zero there).
  const torch::Tensor rows = weights.in % 4 == 0 ? x.contiguous()
                                                 : torch::constant_pad_nd(x, {0, groups * 4 - weights.in}).contiguous();
  torch::Tensor acc = torch::empty({m, blocks * kBlock}, torch::kInt);
  const BlockFn one = block_for<1>(static_cast<int>(m), std::make_integer_sequence<int, kFewRows>{});
  const BlockFn two = m <= kPairRows ? block_for<2>(static_cast<int>(m), std::make_integer_sequence<int, kPairRows>{}) : nullptr;
  const uint8_t* xs = rows.data_ptr<uint8_t>();
  const int8_t* ws = weights.blocks.data_ptr<int8_t>();
  int32_t* out = acc.data_ptr<int32_t>();
  // Units of two blocks (the last one alone when their count is odd), or of one past kPairRows rows.
  const int64_t per_unit = two ? 2 : 1, units = ceil_div(blocks, per_unit);
  at::parallel_for(0, units, 1, [&](int64_t begin, int64_t end) {
    for (int64_t u = begin; u < end; ++u) {
      const int64_t b = u * per_unit;
      const BlockFn fn = two && b + 1 < blocks ? two : one;
      fn(xs, groups * 4, ws + b * groups * 64, groups, out + b * kBlock, blocks * kBlock);
    }
  });
  return acc.narrow(1, 0, weights.out);
}

}  // namespace toi::model
