// PackedLinear in fp32, bf16 and int8 against LibTorch's linear: any row count, with and without
// bias, signed and unsigned inputs (the int8 products' two quantisations), the cache following
// weight changes, and the quantisation itself.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"
#include "model/int8_backbone.h"
#include "model/machine.h"
#include "model/onednn_gemm.h"
#include "model/packed_linear.h"

namespace toi::model {
namespace {

class OnednnBackend {
 public:
  OnednnBackend() : previous_(gemm_backend()) { set_gemm_backend(GemmBackend::kOneDnn); }
  ~OnednnBackend() { set_gemm_backend(previous_); }

 private:
  GemmBackend previous_;
};

// max |a - b| / max |b|
double relative_error(const torch::Tensor& a, const torch::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  return (a - b).abs().max().item<double>() / std::max(1e-12, b.abs().max().item<double>());
}

TEST(PackedLinear, Fp32MatchesLinearForAnyRowCount) {
  torch::manual_seed(4);
  const torch::Tensor w = torch::randn({48, 300}) * 0.05, b = torch::randn({48});
  PackedLinear packed(w, b);
  for (int64_t m : {1, 5, 80, 161}) {
    const torch::Tensor x = torch::randn({m, 300});
    EXPECT_LE(relative_error(packed.forward(x), torch::nn::functional::linear(x, w, b)), 1e-5) << m;
  }
  EXPECT_EQ(packed.forward(torch::randn({0, 300})).sizes(), (std::vector<int64_t>{0, 48}));
  EXPECT_THROW(packed.forward(torch::randn({2, 299})), Error);
}

// bf16 and int8 against fp32, for rows 1..161, with and without bias, inputs of either sign.
// Bounds: bf16 rounds weights and inputs to 8 significant bits (relative 2^-8 each); int8 to
// 1/127 of each weight row's and 1/255 (1/127 without VNNI) of the input's range.
TEST(PackedLinear, Bf16AndInt8StayCloseToFp32) {
  torch::manual_seed(5);
  torch::NoGradGuard no_grad;
  const torch::Tensor w = torch::randn({64, 512}) * 0.05, b = torch::randn({64});
  std::vector<LinearPrecision> precisions{LinearPrecision::kInt8};
  if (cpu_has_bf16_kernels()) precisions.push_back(LinearPrecision::kBf16);
  for (LinearPrecision p : precisions) {
    for (bool bias : {true, false}) {
      PackedLinear packed(w, bias ? b : torch::Tensor(), p);
      for (int64_t m : {1, 10, 161}) {
        for (bool signed_input : {false, true}) {
          const torch::Tensor x = signed_input ? torch::randn({m, 512}) : torch::rand({m, 512});
          const torch::Tensor ref = torch::nn::functional::linear(x, w, bias ? b : torch::Tensor());
          const double bound = p == LinearPrecision::kBf16 ? 0.02 : 0.04;
          EXPECT_LE(relative_error(packed.forward(x), ref), bound)
              << linear_precision_name(p) << " bias " << bias << " rows " << m << " signed " << signed_input;
        }
      }
    }
  }
}

// int8 equals the fp32 product of its own quantised operands (up to float summation order): the
// quantisation is all that differs, bias and per-output scales are applied as documented.
TEST(PackedLinear, Int8IsTheProductOfItsQuantisedOperands) {
  torch::manual_seed(6);
  torch::NoGradGuard no_grad;
  const torch::Tensor w = torch::randn({32, 256}) * 0.05, b = torch::randn({32});
  PackedLinear packed(w, b, LinearPrecision::kInt8);
  const torch::Tensor wscale = w.abs().amax(1, true) / 127.0;
  const torch::Tensor wq = (w / wscale).round().clamp(-127, 127) * wscale;
  for (bool signed_input : {false, true}) {
    const torch::Tensor x = signed_input ? torch::randn({7, 256}) : torch::rand({7, 256});
    const QuantisedActivations q = quantise_activations(x, int8_full_range());
    EXPECT_EQ(q.values.scalar_type(), torch::kByte);
    EXPECT_EQ(q.zero, signed_input ? (int8_full_range() ? 128 : 64) : 0);
    const torch::Tensor xq = (q.values.to(torch::kFloat) - q.zero) * q.scale;
    EXPECT_LE((xq - x).abs().max().item<double>(), 0.5 * q.scale * 1.0001);
    EXPECT_LE(relative_error(packed.forward(x), torch::nn::functional::linear(xq, wq, b)), 1e-5);
  }
}

TEST(PackedLinear, QuantisationUsesTheInputsOwnRange) {
  const QuantisedActivations u = quantise_activations(torch::tensor({0.0f, 1.0f, 2.55f}), true);
  EXPECT_NEAR(u.scale, 0.01, 1e-7);
  EXPECT_EQ(u.values[2].item<int>(), 255);
  const QuantisedActivations seven = quantise_activations(torch::tensor({0.0f, 1.27f}), false);
  EXPECT_EQ(seven.values[1].item<int>(), 127);
  const QuantisedActivations s = quantise_activations(torch::tensor({-1.27f, 0.5f}), true);
  EXPECT_EQ(s.zero, 128);
  EXPECT_EQ(s.values[0].item<int>(), 1);  // -127 steps below the zero point
  const QuantisedActivations s7 = quantise_activations(torch::tensor({-0.63f, 0.63f}), false);
  EXPECT_EQ(s7.zero, 64);
  EXPECT_EQ(s7.values[0].item<int>(), 1);
  EXPECT_EQ(s7.values[1].item<int>(), 127);  // within 7 bits
  EXPECT_EQ(quantise_activations(torch::zeros({4}), true).values.sum().item<int>(), 0);
}

// Whatever path computes it (AVX-512 passes or LibTorch's ops), the quantisation is its formula
// to the bit: the range from min and max, u8 = clamp(round(x / scale) + zero, 0, levels) with
// round half to even; sizes with and without a tail of 16, both signs, 8 and 7 bits.
TEST(PackedLinear, QuantisationIsItsFormulaExactly) {
  torch::manual_seed(9);
  for (int64_t n : {1, 17, 100003}) {
    for (bool signed_input : {false, true}) {
      for (bool full : {true, false}) {
        torch::Tensor x = signed_input ? torch::randn({n}) : torch::rand({n});
        if (n > 4) x.narrow(0, 0, 4).copy_(torch::tensor({0.5f, 1.5f, 2.5f, -0.0f}) * (signed_input ? 0.01f : 0.001f));
        const QuantisedActivations q = quantise_activations(x, full);
        const float levels = full ? 255.f : 127.f, lo = x.min().item<float>(), hi = x.max().item<float>();
        const int zero = lo >= 0 ? 0 : static_cast<int>(levels + 1) / 2;
        const float top = lo >= 0 ? hi : std::max(-lo, hi), steps = lo >= 0 ? levels : static_cast<float>(zero - 1);
        EXPECT_EQ(q.zero, zero);
        EXPECT_EQ(q.scale, top / steps);
        const torch::Tensor expected = x.mul(1.0f / q.scale).round().add(zero).clamp(0.0f, levels).to(torch::kByte);
        EXPECT_TRUE(torch::equal(q.values, expected)) << n << " signed " << signed_input << " full " << full;
      }
    }
  }
}

TEST(PackedLinear, CacheFollowsWeightChangesAndPrecision) {
  torch::manual_seed(7);
  OnednnBackend backend;
  torch::NoGradGuard no_grad;
  torch::Tensor w = torch::randn({16, 32}), b = torch::randn({16});
  const torch::Tensor x = torch::randn({6, 32});
  PackedLinearCache cache;
  auto ref = [&] { return torch::nn::functional::linear(x, w, b); };
  EXPECT_LE(relative_error(cache.linear(x, w, b), ref()), 1e-5);
  w.mul_(-2.0);  // in place: bumps the version counter
  EXPECT_LE(relative_error(cache.linear(x, w, b), ref()), 1e-5);
  b.add_(1.0);
  EXPECT_LE(relative_error(cache.linear(x, w, b), ref()), 1e-5);
  EXPECT_LE(relative_error(cache.linear(x, w, b, LinearPrecision::kInt8), ref()), 0.04);
  torch::Tensor w2 = torch::randn({16, 32});  // another tensor altogether
  EXPECT_LE(relative_error(cache.linear(x, w2, b), torch::nn::functional::linear(x, w2, b)), 1e-5);
}

// A memory-bound product keeps one precision and one packed copy whatever its row count: a new
// frame's 10 rows and the 10 + 30 of a frame where two tracks start (before, 30 rows switched it
// to bf16 and back, repacking 52 M weights twice a frame); with the few-row kernel, in chunks of
// kFewRows rows, each the product of its rows.
TEST(PackedLinear, MemoryBoundProductsKeepOnePackedCopyForAnyRowCount) {
  torch::manual_seed(8);
  OnednnBackend backend;
  torch::NoGradGuard no_grad;
  const torch::Tensor w = torch::randn({48, 256}), b = torch::randn({48});
  const LinearPrecision p = memory_bound_precision(LinearPrecision::kInt8);
  EXPECT_EQ(p, few_row_int8_applies(1) || !cpu_has_native_bf16() ? LinearPrecision::kInt8 : LinearPrecision::kBf16);
  EXPECT_EQ(memory_bound_precision(LinearPrecision::kFp32), LinearPrecision::kFp32);
  PackedLinearCache cache;
  for (int64_t rows : std::vector<int64_t>{10, 40, 10, 3 * kFewRows, 1}) {
    const torch::Tensor x = torch::rand({rows, 256});
    const torch::Tensor y = cache.memory_bound_linear(x, w, b, p);
    EXPECT_LE(relative_error(y, torch::nn::functional::linear(x, w, b)), 0.04) << rows << " rows";
    if (p == LinearPrecision::kInt8 && few_row_int8_applies(1) && rows > kFewRows) {
      PackedLinearCache chunk;  // the rows of a chunk are quantised over that chunk's own range
      const torch::Tensor tail = x.narrow(0, kFewRows, rows - kFewRows);
      EXPECT_TRUE(torch::equal(y.narrow(0, 0, kFewRows), chunk.linear(x.narrow(0, 0, kFewRows), w, b, p)));
      EXPECT_TRUE(torch::equal(y.narrow(0, kFewRows, std::min(kFewRows, rows - kFewRows)),
                               chunk.linear(tail.narrow(0, 0, std::min(kFewRows, rows - kFewRows)), w, b, p)));
    }
  }
  EXPECT_EQ(cache.packs(), 1) << "one packed copy served every row count";
}

TEST(PackedLinear, ReducedPrecisionIsInferenceOnly) {
  PackedLinearCache cache;
  const torch::Tensor w = torch::randn({4, 8}, torch::requires_grad()), b = torch::randn({4});
  EXPECT_THROW(cache.linear(torch::randn({2, 8}), w, b, LinearPrecision::kInt8), Error);
}

}  // namespace
}  // namespace toi::model
