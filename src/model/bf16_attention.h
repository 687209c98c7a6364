#pragma once
// The core of multi-head attention in one pass per (object, head) with AVX-512 BF16, for the
// reduced-precision heads (attention_heads(..., bf16), model/guidance.h): S = Q K^T, P =
// softmax(S) and O = P V, where oneDNN's path writes S [V, heads, Lq, Lk] in fp32, reads it back
// for the softmax, writes P and reads it again. Here a block of 3 query rows keeps its scores in
// registers (up to 8 x 16 keys), takes the softmax there, and multiplies P V from a 512-byte row
// buffer; Q, K and V are read once each, rounded to bf16 as oneDNN's bf16 path rounds them.
//
// Layouts (h = head, d = 0 .. hd-1 its channels, pairs as vdpbf16ps reads them, the lower index
// in the low half of each 32-bit lane):
//   K of a key set, per head: [hd / 2][16 KB] pairs (K[j][2i], K[j][2i+1]), keys j past Lk zero;
//   V of a key set, per head: [8 KB][hd] pairs (V[2i][d], V[2i+1][d]), keys past Lk zero;
//   Q rows of an object and head: bf16 [3 ceil(Lq / 3)][hd], rows past Lq zero.
// Sums are fp32; P is rounded to bf16 before its product, then scaled by 1 / sum in fp32 (oneDNN's
// path rounds the normalised P: the same relative rounding). Standard library and LibTorch only.
#include <torch/torch.h>

#include <cstdint>

namespace toi::model {

// Whether this CPU has AVX-512 F, BW and BF16, and the sizes fit the kernel: hd in {16, 32, 64,
// 128} (hd / 16 output blocks of 16 per row; the paper's 1,024 / 8 heads and the testbed's 128 / 4)
// and 1 <= Lk <= 128 (at most 8 blocks of 16 scores).
bool bf16_attention_applies(int64_t head_dim, int64_t keys);

// q [Lq, V, E] fp32 (unit stride in E), the queries once times q_scale (1 / sqrt(hd) when q is
// not yet scaled; applied before rounding); k, v [Lk, S, E] fp32 (unit stride in E); source [V]
// int64 in [0, S): the key set object o attends to (the spatial MHSA: o; DISG: its clip) ->
// O [Lq, V, E] fp32, the heads' outputs concatenated: a transposed view of object-major storage
// [V, Lq, E] (each object's rows one block, as the OIE reads them). Requires
// bf16_attention_applies(E / heads, Lk).
torch::Tensor bf16_attention(int64_t heads, const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                             const torch::Tensor& source, double q_scale = 1.0);

}  // namespace toi::model
