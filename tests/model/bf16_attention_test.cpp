// The one-pass bf16 attention (model/bf16_attention.h) against the same arithmetic written with
// LibTorch's operations: q (times its scale), k and v rounded to bf16, scores summed in fp32,
// P = exp(S - max) rounded to bf16, O = P V / sum(exp). Close to that to 1e-3 (the kernel's exp
// differs from LibTorch's by ~1e-7, which can flip a rounding of P), and to the fp32 attention to
// bf16's precision, for every key count the kernel takes (1-128: padded blocks, masked tails),
// every head width, own and shared key sets, and query counts that leave a partial row block.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/error.h"
#include "model/bf16_attention.h"
#include "model/guidance.h"
#include "model/onednn_gemm.h"

namespace toi::model {
namespace {

double largest_diff(const torch::Tensor& a, const torch::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  return (a - b).abs().max().item<double>();
}

torch::Tensor bf16_rounded(const torch::Tensor& x) { return x.to(torch::kBFloat16).to(torch::kFloat); }

// The kernel's arithmetic with LibTorch's ops: q [Lq, V, E], k / v [Lk, S, E], source [V].
torch::Tensor emulated(int64_t heads, const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                       const torch::Tensor& source, double scale) {
  const int64_t lq = q.size(0), n = q.size(1), e = q.size(2), hd = e / heads;
  const auto per_head = [&](const torch::Tensor& x) {  // [L, V, E] -> [V, heads, L, hd]
    return x.reshape({x.size(0), n, heads, hd}).permute({1, 2, 0, 3});
  };
  const torch::Tensor qh = per_head(bf16_rounded(q * scale));
  const torch::Tensor kh = per_head(bf16_rounded(k.index_select(1, source)));
  const torch::Tensor vh = per_head(bf16_rounded(v.index_select(1, source)));
  const torch::Tensor s = torch::matmul(qh, kh.transpose(-1, -2));  // [V, heads, Lq, Lk]
  const torch::Tensor ex = torch::exp(s - std::get<0>(s.max(-1, true)));
  const torch::Tensor o = torch::matmul(bf16_rounded(ex), vh) / ex.sum(-1, true);  // [V, heads, Lq, hd]
  return o.permute({2, 0, 1, 3}).reshape({lq, n, e});
}

TEST(Bf16Attention, AppliesOnlyToTheSizesItsKernelsHold) {
  EXPECT_FALSE(bf16_attention_applies(48, 16));
  EXPECT_FALSE(bf16_attention_applies(8, 16));
  EXPECT_FALSE(bf16_attention_applies(128, 129));
  EXPECT_FALSE(bf16_attention_applies(128, 0));
}

TEST(Bf16Attention, EqualsItsArithmeticAndStaysNearFp32) {
  if (!bf16_attention_applies(128, 100)) GTEST_SKIP() << "this CPU has no AVX-512 BF16";
  set_gemm_backend(GemmBackend::kOneDnn);
  torch::NoGradGuard no_grad;
  torch::manual_seed(31);
  for (const int64_t hd : {16, 32, 64, 128}) {
    torch::nn::MultiheadAttention attention(torch::nn::MultiheadAttentionOptions(2 * hd, 2));
    attention->eval();
    const double scale = 1.0 / std::sqrt(static_cast<double>(hd));
    for (const int64_t lk : {1, 7, 16, 17, 100, 128}) {
      for (const int64_t lq : {1, 5, 100}) {
        // own keys (the spatial MHSA): object o reads key set o; q a strided chunk as in place
        const auto qkv = torch::randn({lq, 3, 6 * hd}).chunk(3, -1);
        const torch::Tensor kk = torch::randn({lk, 3, 2 * hd}), vv = torch::randn({lk, 3, 2 * hd});
        const torch::Tensor own = torch::arange(3);
        const torch::Tensor got = bf16_attention(2, qkv[0], kk, vv, own, scale);
        const std::string where = "hd " + std::to_string(hd) + " lk " + std::to_string(lk) + " lq " + std::to_string(lq);
        EXPECT_LT(largest_diff(got, emulated(2, qkv[0], kk, vv, own, scale)), 1e-3) << where;
        EXPECT_TRUE(got.transpose(0, 1).is_contiguous()) << "object-major storage, " << where;
        const torch::Tensor fp32 = attention_heads(attention, qkv[0] * scale, kk, vv);
        EXPECT_LT(largest_diff(got, fp32), 0.05) << where;
        // attention_heads' bf16 path runs this kernel
        EXPECT_TRUE(attention_heads(attention, qkv[0], kk, vv, {}, true, scale).equal(got)) << where;
        // shared key sets (DISG): the objects of two clips, in any order
        const torch::Tensor source = torch::tensor({1, 0, 1}, torch::kLong);
        const torch::Tensor kv = torch::randn({lk, 3, 4 * hd});
        const auto kv2 = kv.chunk(2, -1);  // strided keys and values, as scene_keys_values gives them
        EXPECT_LT(largest_diff(bf16_attention(2, qkv[0], kv2[0], kv2[1], source, scale),
                           emulated(2, qkv[0], kv2[0], kv2[1], source, scale)),
                  1e-3)
            << where;
      }
    }
  }
}

TEST(Bf16Attention, RefusesOperandsItCannotRead) {
  if (!bf16_attention_applies(128, 100)) GTEST_SKIP() << "this CPU has no AVX-512 BF16";
  const torch::Tensor q = torch::randn({4, 2, 256}), k = torch::randn({8, 2, 256});
  EXPECT_THROW(bf16_attention(2, q, k, k, torch::tensor({0, 2}, torch::kLong)), Error);   // set 2 of 2
  EXPECT_THROW(bf16_attention(32, q, k, k, torch::arange(2)), Error);                      // hd 8
  EXPECT_THROW(bf16_attention(2, q, k, torch::randn({8, 2, 128}), torch::arange(2)), Error);  // v's shape
}

}  // namespace
}  // namespace toi::model
