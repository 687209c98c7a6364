#pragma once
// u8 x s8 products of few rows with AVX-512 VNNI (vpdpbusd), for PackedLinear's kInt8 when a
// call has at most kFewRows rows: a new frame's 10 objects through the LSTM input projection
// (1024 x 51,200 weights a stream) or the OIE's two products (256 x 102,400). There the product
// reads each weight once for 10 multiply-adds, so its time is the bytes read: int8 weights are
// half of bf16's, and oneDNN 2.6's int8 inner product is not bandwidth-bound at so few rows.
//
// Layout: the weights [N, K] s8 in blocks of 16 outputs x 4 inputs, [ceil(N/16)][ceil(K/4)][16][4]
// (zeros past N and K), so that one 64-byte load feeds one vpdpbusd per row. Each block of 16
// outputs keeps one 16-lane int32 accumulator per row in a register; up to 12 rows, two blocks
// share a pass, so that each row's broadcast feeds two vpdpbusd, and the weights are prefetched
// 4 KiB ahead. The blocks (pairs) are split over LibTorch's threads. Standard library and
// LibTorch only (no oneDNN).
#include <torch/torch.h>

#include <cstdint>

namespace toi::model {

inline constexpr int64_t kFewRows = 16;

// Whether this CPU has AVX-512 F, BW and VNNI (the kernel is compiled for them whatever the
// build's -march; it is only called when this is true).
bool few_row_int8_available();

struct FewRowWeights {
  torch::Tensor blocks;  // kChar [ceil(N/16) * ceil(K/4) * 64], 64-byte aligned rows of the layout above
  int64_t out = 0, in = 0;
};
// weights: [N, K] kChar contiguous.
FewRowWeights pack_few_row_weights(const torch::Tensor& weights);

// acc [M, N] int32 = x [M, K] (kByte, contiguous) . weights^T, M in [1, kFewRows].
torch::Tensor few_row_product(const torch::Tensor& x, const FewRowWeights& weights);

}  // namespace toi::model
