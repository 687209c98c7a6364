#include "model/cell_layout.h"

#include <ATen/Parallel.h>
#include <immintrin.h>

#include <algorithm>

#include "core/error.h"
#include "model/machine.h"

// GCC 12's AVX-512 intrinsics start some results from _mm512_undefined_*(), which -Wuninitialized
// reports once they are inlined (GCC bug 105593): nothing here reads an undefined value.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace toi::model {
namespace {

constexpr int64_t kBlock = 16;  // channels (and, with AVX-512, cells) a block

// The 16 x 16 floats r[i][j] -> r[j][i] in registers: pairs, quads, then 128- and 256-bit lanes.
__attribute__((target("avx512f"))) inline void transpose16(__m512 (&r)[16]) {
  __m512 t[16];
#pragma GCC unroll 16
  for (int i = 0; i < 16; i += 2) {
    t[i] = _mm512_unpacklo_ps(r[i], r[i + 1]);
    t[i + 1] = _mm512_unpackhi_ps(r[i], r[i + 1]);
  }
#pragma GCC unroll 16
  for (int i = 0; i < 16; i += 4) {
    r[i] = _mm512_shuffle_ps(t[i], t[i + 2], _MM_SHUFFLE(1, 0, 1, 0));
    r[i + 1] = _mm512_shuffle_ps(t[i], t[i + 2], _MM_SHUFFLE(3, 2, 3, 2));
    r[i + 2] = _mm512_shuffle_ps(t[i + 1], t[i + 3], _MM_SHUFFLE(1, 0, 1, 0));
    r[i + 3] = _mm512_shuffle_ps(t[i + 1], t[i + 3], _MM_SHUFFLE(3, 2, 3, 2));
  }
#pragma GCC unroll 16
  for (int i = 0; i < 4; ++i) {  // 128-bit lanes: rows i, i + 4 and i + 8, i + 12
    t[i] = _mm512_shuffle_f32x4(r[i], r[i + 4], 0x88);
    t[i + 4] = _mm512_shuffle_f32x4(r[i], r[i + 4], 0xdd);
    t[i + 8] = _mm512_shuffle_f32x4(r[i + 8], r[i + 12], 0x88);
    t[i + 12] = _mm512_shuffle_f32x4(r[i + 8], r[i + 12], 0xdd);
  }
#pragma GCC unroll 16
  for (int i = 0; i < 8; ++i) {
    r[i] = _mm512_shuffle_f32x4(t[i], t[i + 8], 0x88);
    r[i + 8] = _mm512_shuffle_f32x4(t[i], t[i + 8], 0xdd);
  }
}

// Cells [r0, r0 + 16) of one object and stream, every whole block of 16 channels: src [C][cells]
// -> dst rows r (stride `row_stride`); each row's channels are written in order.
__attribute__((target("avx512f"))) void move_cells_avx512(const float* src, int64_t cells, int64_t c, int64_t r0,
                                                          float* dst, int64_t row_stride) {
  for (int64_t c0 = 0; c0 + kBlock <= c; c0 += kBlock) {
    __m512 r[16];
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i) r[i] = _mm512_loadu_ps(src + (c0 + i) * cells + r0);
    transpose16(r);  // r[j] = channel c0 .. c0 + 15 of cell r0 + j
#pragma GCC unroll 16
    for (int j = 0; j < 16; ++j) _mm512_storeu_ps(dst + (r0 + j) * row_stride + c0, r[j]);
  }
}

// Channels [c0, c1) of `rows` cells from src (channel ch's cells at src + ch * cells) -> dst rows.
void move_block_portable(const float* src, int64_t cells, int64_t c0, int64_t c1, float* dst, int64_t row_stride,
                         int64_t rows) {
  for (int64_t r = 0; r < rows; ++r) {
    float* row = dst + r * row_stride;
    for (int64_t ch = c0; ch < c1; ++ch) row[ch] = src[ch * cells + r];
  }
}

torch::Tensor blocked(const torch::Tensor& frame, const torch::Tensor& flow, bool avx512) {
  if (frame.dim() != 4 || frame.sizes() != flow.sizes())
    throw Error("cells_first: expected frame and flow [V, C, R, R] of one shape");
  const torch::Tensor a = frame.contiguous(), b = flow.contiguous();
  const int64_t v = a.size(0), c = a.size(1), cells = a.size(2) * a.size(3), row_stride = v * 2 * c;
  torch::Tensor out = torch::empty({cells, v, 2 * c});
  float* dst = out.data_ptr<float>();
  // Object o's stream s (0: frame, 1: flow): its source planes, and its half of cell 0's row.
  auto source = [&](int64_t o, int64_t s) { return (s == 0 ? a : b).data_ptr<float>() + o * c * cells; };
  auto target = [&](int64_t o, int64_t s) { return dst + o * 2 * c + s * c; };
  if (avx512 && cells >= kBlock) {
    // Jobs of 16 cells: whole blocks of channels by registers, the channels past them by the
    // loop; the last job also takes the cells past the last whole block, every channel.
    const int64_t cell_blocks = cells / kBlock, whole = c / kBlock * kBlock, done = cell_blocks * kBlock;
    at::parallel_for(0, 2 * v * cell_blocks, 1, [&](int64_t begin, int64_t end) {
      for (int64_t job = begin; job < end; ++job) {
        const int64_t o = job / (2 * cell_blocks), s = (job / cell_blocks) % 2, r0 = (job % cell_blocks) * kBlock;
        const float* src = source(o, s);
        float* base = target(o, s);
        move_cells_avx512(src, cells, c, r0, base, row_stride);
        if (whole < c) move_block_portable(src + r0, cells, whole, c, base + r0 * row_stride, row_stride, kBlock);
        if (r0 + kBlock == done && done < cells)
          move_block_portable(src + done, cells, 0, c, base + done * row_stride, row_stride, cells - done);
      }
    });
    return out;
  }
  const int64_t blocks = (c + kBlock - 1) / kBlock;  // jobs of 16 channels along every cell
  at::parallel_for(0, 2 * v * blocks, 1, [&](int64_t begin, int64_t end) {
    for (int64_t job = begin; job < end; ++job) {
      const int64_t o = job / (2 * blocks), s = (job / blocks) % 2, c0 = (job % blocks) * kBlock;
      move_block_portable(source(o, s), cells, c0, std::min(c, c0 + kBlock), target(o, s), row_stride, cells);
    }
  });
  return out;
}

}  // namespace

torch::Tensor cells_first(const torch::Tensor& frame, const torch::Tensor& flow) {
  if (frame.scalar_type() != torch::kFloat || flow.scalar_type() != torch::kFloat)
    return torch::cat({frame, flow}, 1).flatten(2).permute({2, 0, 1}).contiguous();
  static const bool avx512 = cpu_has_flag("avx512f");
  return blocked(frame, flow, avx512);
}

torch::Tensor cells_first_portable(const torch::Tensor& frame, const torch::Tensor& flow) {
  if (frame.scalar_type() != torch::kFloat || flow.scalar_type() != torch::kFloat)
    throw Error("cells_first_portable: expected fp32 features");
  return blocked(frame, flow, false);
}

}  // namespace toi::model

#pragma GCC diagnostic pop
