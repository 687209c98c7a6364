#include "infer/clip_mean.h"

#include <ATen/Parallel.h>
#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "model/machine.h"

// GCC 12 flags the AVX-512 intrinsics' own undefined first operands.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace toi::infer {
namespace clip_mean_detail {

// acc[i] (+)= row[i] for a row of fp32 or bf16 values (bf16: the high half of an fp32, a shift).
// Cloned per instruction set (the build has no -march).
#define TOI_ROW_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
TOI_ROW_CLONES void add_row(float* acc, const float* row, int64_t d, bool first) {
  if (first) std::copy(row, row + d, acc);
  else
    for (int64_t i = 0; i < d; ++i) acc[i] += row[i];
}
TOI_ROW_CLONES void add_row(float* acc, const uint16_t* row, int64_t d, bool first) {
  for (int64_t i = 0; i < d; ++i) {
    const uint32_t bits = static_cast<uint32_t>(row[i]) << 16;
    float f;
    std::memcpy(&f, &bits, sizeof f);
    acc[i] = first ? f : acc[i] + f;
  }
}
TOI_ROW_CLONES void divide_row(float* acc, int64_t d, float by) {
  for (int64_t i = 0; i < d; ++i) acc[i] /= by;
}
#undef TOI_ROW_CLONES

template <typename Value>
void portable_object(const Value* const* rows, int T, int64_t d, float* out) {
  for (int t = 0; t < T; ++t) add_row(out, rows[t], d, t == 0);
  divide_row(out, d, static_cast<float>(T));
}

#define TOI_AVX512 __attribute__((target("avx512f,avx512bw,avx512vl")))
// 16 values of a row from i, the lanes of `mask` (the others zero), as fp32.
TOI_AVX512 inline __m512 load16(const float* row, int64_t i, __mmask16 mask) {
  return _mm512_maskz_loadu_ps(mask, row + i);
}
TOI_AVX512 inline __m512 load16(const uint16_t* row, int64_t i, __mmask16 mask) {
  const __m512i wide = _mm512_cvtepu16_epi32(_mm256_maskz_loadu_epi16(mask, row + i));
  return _mm512_castsi512_ps(_mm512_slli_epi32(wide, 16));
}

// One object's mean: 32 values a step in two registers (one register a step read half as fast:
// 0.87-1.01 against 0.64-0.65 ms for both streams at paper size), then 16 at a time, the last
// ones masked.
template <typename Value>
TOI_AVX512 void avx512_object(const Value* const* rows, int T, int64_t d, float* out) {
  const __m512 by = _mm512_set1_ps(static_cast<float>(T));
  int64_t i = 0;
  for (; i + 32 <= d; i += 32) {
    __m512 lo = load16(rows[0], i, 0xFFFF), hi = load16(rows[0], i + 16, 0xFFFF);
    for (int t = 1; t < T; ++t) {
      lo = _mm512_add_ps(lo, load16(rows[t], i, 0xFFFF));
      hi = _mm512_add_ps(hi, load16(rows[t], i + 16, 0xFFFF));
    }
    _mm512_storeu_ps(out + i, _mm512_div_ps(lo, by));
    _mm512_storeu_ps(out + i + 16, _mm512_div_ps(hi, by));
  }
  for (; i < d; i += 16) {
    const __mmask16 mask = d - i >= 16 ? __mmask16{0xFFFF} : static_cast<__mmask16>((1u << (d - i)) - 1);
    __m512 sum = load16(rows[0], i, mask);
    for (int t = 1; t < T; ++t) sum = _mm512_add_ps(sum, load16(rows[t], i, mask));
    _mm512_mask_storeu_ps(out + i, mask, _mm512_div_ps(sum, by));
  }
}
#undef TOI_AVX512

template <typename Value>
void each_object(const std::vector<const void*>& rows, int64_t n, int T, int64_t d, bool avx512, float* out) {
  at::parallel_for(0, n, 1, [&](int64_t begin, int64_t end) {
    for (int64_t o = begin; o < end; ++o) {
      const auto* object = reinterpret_cast<const Value* const*>(rows.data() + o * T);  // [T] rows
      if (avx512)
        avx512_object(object, T, d, out + o * d);
      else
        portable_object(object, T, d, out + o * d);
    }
  });
}

void mean(const std::vector<const void*>& rows, int64_t n, int T, int64_t d, RowType type, bool avx512, float* out) {
  if (type == RowType::kBf16)
    each_object<uint16_t>(rows, n, T, d, avx512, out);
  else
    each_object<float>(rows, n, T, d, avx512, out);
}

}  // namespace clip_mean_detail

void mean_over_t(const std::vector<const void*>& rows, int64_t n, int T, int64_t d, RowType type, float* out) {
  static const bool avx512 = model::cpu_has_avx512bw() && model::cpu_has_flag("avx512vl");
  clip_mean_detail::mean(rows, n, T, d, type, avx512, out);
}

void mean_over_t_portable(const std::vector<const void*>& rows, int64_t n, int T, int64_t d, RowType type,
                          float* out) {
  clip_mean_detail::mean(rows, n, T, d, type, false, out);
}

}  // namespace toi::infer

#pragma GCC diagnostic pop
