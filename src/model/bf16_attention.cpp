#include "model/bf16_attention.h"

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "model/avx512_math.h"
#include "model/machine.h"

// GCC 12's AVX-512 intrinsics start some results from _mm512_undefined_*(), which -Wuninitialized
// reports once they are inlined (GCC bug 105593): nothing here reads an undefined value. (Pushed
// and popped: the unity build compiles other files after this one.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#define TOI_BF16_KERNEL __attribute__((target("avx512f,avx512bw,avx512bf16")))

namespace toi::model {
namespace {

void require(bool ok, const char* what) {
  if (!ok) throw Error(std::string("bf16_attention: ") + what);
}

constexpr int kRows = 3;  // query rows a block: 3 x 8 accumulators + 3 broadcasts + 1 load fit 32 registers

// Where one (key set, head)'s packed keys and values are, and how many keys.
struct PackedHead {
  const uint32_t* keys;    // [hd / 2][16 KB]
  const uint32_t* values;  // [8 KB][hd]
  int64_t lk;
};

TOI_BF16_KERNEL inline __m256i to_bf16(__m512 x) { return reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(x)); }

TOI_BF16_KERNEL inline __m512 dot_pairs(__m512 sum, __m512i a, __m512i b) {
  return _mm512_dpbf16_ps(sum, reinterpret_cast<__m512bh>(a), reinterpret_cast<__m512bh>(b));
}

// hd floats -> hd bf16 (hd % 16 == 0), each times `scale` first.
TOI_BF16_KERNEL void row_to_bf16(const float* x, int64_t hd, uint16_t* out, float scale = 1.0f) {
  const __m512 s = _mm512_set1_ps(scale);
  for (int64_t d = 0; d < hd; d += 16)
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + d), to_bf16(_mm512_mul_ps(_mm512_loadu_ps(x + d), s)));
}

// K rows k + j * stride (j < lk, hd channels each) -> [hd / 2][16 kb] pairs, keys past lk zero.
TOI_BF16_KERNEL void pack_keys(const float* k, int64_t stride, int64_t lk, int64_t hd, int64_t kb, uint32_t* out) {
  const int64_t width = 16 * kb;
  std::memset(out, 0, sizeof(uint32_t) * (hd / 2) * width);
  alignas(64) uint32_t row[64];  // one key's hd / 2 pairs
  for (int64_t j = 0; j < lk; ++j) {
    if (j + 2 < lk)
      for (int64_t d = 0; d < hd; d += 16) _mm_prefetch(reinterpret_cast<const char*>(k + (j + 2) * stride + d), _MM_HINT_T0);
    row_to_bf16(k + j * stride, hd, reinterpret_cast<uint16_t*>(row));
    for (int64_t i = 0; i < hd / 2; ++i) out[i * width + j] = row[i];
  }
}

// 16 bf16 of V's row j (zero past lk) widened to the low halves of 16 lanes.
TOI_BF16_KERNEL inline __m512i value_half(const float* v, int64_t stride, int64_t lk, int64_t j, int64_t d) {
  return j < lk ? _mm512_cvtepu16_epi32(to_bf16(_mm512_loadu_ps(v + j * stride + d))) : _mm512_setzero_si512();
}

// V rows -> [8 kb][hd] pairs (V[2i][d], V[2i+1][d]), keys past lk zero.
TOI_BF16_KERNEL void pack_values(const float* v, int64_t stride, int64_t lk, int64_t hd, int64_t kb, uint32_t* out) {
  for (int64_t i = 0; i < 8 * kb; ++i) {
    for (int64_t j = 2 * i + 2; j < std::min(lk, 2 * i + 4); ++j)  // the next pair of rows
      for (int64_t d = 0; d < hd; d += 16) _mm_prefetch(reinterpret_cast<const char*>(v + j * stride + d), _MM_HINT_T0);
    for (int64_t d = 0; d < hd; d += 16)
      _mm512_storeu_si512(out + i * hd + d, _mm512_or_si512(value_half(v, stride, lk, 2 * i, d),
                                                            _mm512_slli_epi32(value_half(v, stride, lk, 2 * i + 1, d), 16)));
  }
}

// P = exp(S - max) over the lk valid keys of each row, in bf16 (zero past lk), and 1 / its sum.
template <int KB>
TOI_BF16_KERNEL inline void row_softmax(__m512 (&s)[kRows][KB], int64_t lk, uint16_t (*p)[16 * KB], float* inv) {
  const int64_t tail = lk - 16 * (KB - 1);
  const __mmask16 last = tail >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << tail) - 1);
  for (int r = 0; r < kRows; ++r) {
    __m512 m = _mm512_set1_ps(-std::numeric_limits<float>::infinity());
#pragma GCC unroll 8
    for (int b = 0; b < KB - 1; ++b) m = _mm512_max_ps(m, s[r][b]);
    m = _mm512_mask_max_ps(m, last, m, s[r][KB - 1]);
    const __m512 top = _mm512_set1_ps(_mm512_reduce_max_ps(m));
    __m512 sum = _mm512_setzero_ps();
#pragma GCC unroll 8
    for (int b = 0; b < KB; ++b) {
      __m512 e = exp16(_mm512_sub_ps(s[r][b], top));
      if (b == KB - 1) e = _mm512_maskz_mov_ps(last, e);
      sum = _mm512_add_ps(sum, e);
      _mm256_store_si256(reinterpret_cast<__m256i*>(p[r] + 16 * b), to_bf16(e));
    }
    inv[r] = 1.0f / _mm512_reduce_add_ps(sum);
  }
}

// kRows query rows (q: [kRows][hd / 2] pairs) against one packed head: out[r] (hd floats, null
// for a padding row) = softmax(q_r K^T) V.
template <int KB, int DB>
TOI_BF16_KERNEL void attend_rows(const uint32_t* q, const PackedHead& head, float* const* out) {
  constexpr int kHalf = 8 * DB;  // hd / 2
  __m512 s[kRows][KB];
#pragma GCC unroll 8
  for (int r = 0; r < kRows; ++r)
#pragma GCC unroll 8
    for (int b = 0; b < KB; ++b) s[r][b] = _mm512_setzero_ps();
  for (int i = 0; i < kHalf; ++i) {  // S = Q K^T, two channels a step
    __m512i a[kRows];
#pragma GCC unroll 8
    for (int r = 0; r < kRows; ++r) a[r] = _mm512_set1_epi32(static_cast<int>(q[r * kHalf + i]));
#pragma GCC unroll 8
    for (int b = 0; b < KB; ++b) {
      const __m512i kv = _mm512_loadu_si512(head.keys + i * 16 * KB + 16 * b);
#pragma GCC unroll 8
      for (int r = 0; r < kRows; ++r) s[r][b] = dot_pairs(s[r][b], a[r], kv);
    }
  }
  alignas(64) uint16_t p[kRows][16 * KB];
  float inv[kRows];
  row_softmax<KB>(s, head.lk, p, inv);
  __m512 o[kRows][DB];
#pragma GCC unroll 8
  for (int r = 0; r < kRows; ++r)
#pragma GCC unroll 8
    for (int b = 0; b < DB; ++b) o[r][b] = _mm512_setzero_ps();
  const int64_t key_pairs = (head.lk + 1) / 2;  // P and V are zero past lk: those steps would add zeros
  for (int64_t i = 0; i < key_pairs; ++i) {  // O = P V, two keys a step
    __m512i a[kRows];
#pragma GCC unroll 8
    for (int r = 0; r < kRows; ++r) a[r] = _mm512_set1_epi32(static_cast<int>(reinterpret_cast<const uint32_t*>(p[r])[i]));
#pragma GCC unroll 8
    for (int b = 0; b < DB; ++b) {
      const __m512i vv = _mm512_loadu_si512(head.values + i * 16 * DB + 16 * b);
#pragma GCC unroll 8
      for (int r = 0; r < kRows; ++r) o[r][b] = dot_pairs(o[r][b], a[r], vv);
    }
  }
  for (int r = 0; r < kRows; ++r) {
    if (!out[r]) continue;
    const __m512 scale = _mm512_set1_ps(inv[r]);
#pragma GCC unroll 8
    for (int b = 0; b < DB; ++b) _mm512_storeu_ps(out[r] + 16 * b, _mm512_mul_ps(o[r][b], scale));
  }
}

using RowKernel = void (*)(const uint32_t*, const PackedHead&, float* const*);

template <int DB, int... KB>
constexpr std::array<RowKernel, sizeof...(KB)> kernels_of(std::integer_sequence<int, KB...>) {
  return {&attend_rows<KB + 1, DB>...};
}

RowKernel row_kernel(int64_t kb, int64_t hd) {
  static constexpr auto k16 = kernels_of<1>(std::make_integer_sequence<int, 8>{});
  static constexpr auto k32 = kernels_of<2>(std::make_integer_sequence<int, 8>{});
  static constexpr auto k64 = kernels_of<4>(std::make_integer_sequence<int, 8>{});
  static constexpr auto k128 = kernels_of<8>(std::make_integer_sequence<int, 8>{});
  return (hd == 16 ? k16 : hd == 32 ? k32 : hd == 64 ? k64 : k128)[kb - 1];
}

// One object's rows of one head: its query rows kRows at a time, through the head's packed keys.
TOI_BF16_KERNEL void attend_object(const float* q, int64_t q_stride, int64_t lq, int64_t hd, float q_scale,
                                   const PackedHead& head, RowKernel kernel, float* out, int64_t out_stride) {
  alignas(64) uint32_t pairs[kRows * 64];  // kRows rows of hd / 2 pairs
  const int64_t half = hd / 2;
  for (int64_t r0 = 0; r0 < lq; r0 += kRows) {
    float* targets[kRows];
    for (int r = 0; r < kRows; ++r) {
      const bool real = r0 + r < lq;
      if (real) row_to_bf16(q + (r0 + r) * q_stride, hd, reinterpret_cast<uint16_t*>(pairs + r * half), q_scale);
      else std::memset(pairs + r * half, 0, sizeof(uint32_t) * half);
      targets[r] = real ? out + (r0 + r) * out_stride : nullptr;
    }
    for (int64_t r = r0 + kRows; r < std::min(lq, r0 + 2 * kRows); ++r)  // the next block's rows, far apart in memory
      for (int64_t d = 0; d < hd; d += 16) _mm_prefetch(reinterpret_cast<const char*>(q + r * q_stride + d), _MM_HINT_T0);
    kernel(pairs, head, targets);
  }
}

// The objects that read each key set: source [V] -> [S] lists.
std::vector<std::vector<int64_t>> readers_of(const torch::Tensor& source, int64_t sets) {
  const torch::Tensor index = source.to(torch::kLong).contiguous();
  const int64_t* set_of = index.data_ptr<int64_t>();
  std::vector<std::vector<int64_t>> readers(sets);
  for (int64_t o = 0; o < index.numel(); ++o) {
    require(set_of[o] >= 0 && set_of[o] < sets, "source out of range");
    readers[set_of[o]].push_back(o);
  }
  return readers;
}

}  // namespace

bool bf16_attention_applies(int64_t head_dim, int64_t keys) {
  static const bool cpu = cpu_has_avx512bw() && cpu_has_flag("avx512_bf16");
  return cpu && (head_dim == 16 || head_dim == 32 || head_dim == 64 || head_dim == 128) && keys >= 1 && keys <= 128;
}

torch::Tensor bf16_attention(int64_t heads, const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                             const torch::Tensor& source, double q_scale) {
  const int64_t lq = q.size(0), n = q.size(1), e = q.size(2), lk = k.size(0), sets = k.size(1), hd = e / heads;
  require(bf16_attention_applies(hd, lk) && e == heads * hd && q.stride(2) == 1 && k.stride(2) == 1 &&
              v.stride(2) == 1 && k.sizes() == v.sizes() && k.size(2) == e && source.numel() == n,
          "unsupported operands");
  const std::vector<std::vector<int64_t>> readers = readers_of(source, sets);
  const int64_t kb = (lk + 15) / 16, block = 8 * kb * hd;  // uint32 a packed K (or V) of one head
  const float *qp = q.data_ptr<float>(), *kp = k.data_ptr<float>(), *vp = v.data_ptr<float>();
  torch::Tensor out = torch::empty({n, lq, e});  // object-major: the folded path reads it so, without a copy
  float* op = out.data_ptr<float>();
  const RowKernel kernel = row_kernel(kb, hd);
  const auto scale = static_cast<float>(q_scale);
  // A unit: one (key set, head) packed once, then every object that reads it (the spatial MHSA:
  // one object, so its keys stay in cache; DISG: the clip's objects).
  at::parallel_for(0, static_cast<int64_t>(readers.size()) * heads, 1, [&](int64_t begin, int64_t end) {
    std::vector<uint32_t> packed(2 * block);
    const PackedHead head{packed.data(), packed.data() + block, lk};
    for (int64_t u = begin; u < end; ++u) {
      const int64_t set = u / heads, h = u % heads;
      if (readers[set].empty()) continue;
      pack_keys(kp + set * k.stride(1) + h * hd, k.stride(0), lk, hd, kb, packed.data());
      pack_values(vp + set * v.stride(1) + h * hd, v.stride(0), lk, hd, kb, packed.data() + block);
      for (const int64_t o : readers[set])
        attend_object(qp + o * q.stride(1) + h * hd, q.stride(0), lq, hd, scale, head, kernel, op + o * lq * e + h * hd, e);
    }
  });
  return out.transpose(0, 1);
}

}  // namespace toi::model

#pragma GCC diagnostic pop
