// The few-row VNNI kernel against exact integer products: every row count it takes (one block a
// pass past 12 rows, two below), output and input counts that are not whole blocks or pairs, the
// extreme values of both operands; and PackedLinear's int8 calls of few rows against many rows
// (the two paths quantise alike).
#include "model/few_row_int8.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"
#include "model/int8_backbone.h"
#include "model/packed_linear.h"

namespace toi::model {
namespace {

#define REQUIRE_VNNI()                                                              \
  if (!few_row_int8_available()) GTEST_SKIP() << "this CPU has no AVX-512 VNNI"

// x [M, K] u8 . w [N, K]^T s8 in int64 (exact).
torch::Tensor exact(const torch::Tensor& x, const torch::Tensor& w) {
  return x.to(torch::kLong).matmul(w.to(torch::kLong).t());
}

TEST(FewRowInt8, EqualsTheExactIntegerProduct) {
  REQUIRE_VNNI();
  torch::manual_seed(11);
  for (auto [n, k] : std::vector<std::pair<int64_t, int64_t>>{{16, 64}, {37, 130}, {5, 3}, {100, 1027}, {64, 200}}) {
    const torch::Tensor w = torch::randint(-127, 128, {n, k}, torch::kLong).to(torch::kChar);
    const FewRowWeights packed = pack_few_row_weights(w);
    for (int64_t m = 1; m <= kFewRows; ++m) {
      const torch::Tensor x = torch::randint(0, 256, {m, k}, torch::kLong).to(torch::kByte);
      const torch::Tensor got = few_row_product(x, packed);
      ASSERT_EQ(got.sizes(), (std::vector<int64_t>{m, n}));
      EXPECT_TRUE(torch::equal(got.to(torch::kLong), exact(x, w))) << n << " x " << k << ", rows " << m;
    }
  }
}

TEST(FewRowInt8, ExtremeOperandsDoNotSaturate) {
  REQUIRE_VNNI();
  const int64_t k = 4096;  // 4096 x 255 x 127: far above 16 bits, within 32
  const torch::Tensor w = torch::cat({torch::full({1, k}, 127, torch::kChar), torch::full({1, k}, -127, torch::kChar)});
  const torch::Tensor x = torch::full({3, k}, 255, torch::kByte);
  const torch::Tensor got = few_row_product(x, pack_few_row_weights(w));
  EXPECT_EQ(got[2][0].item<int64_t>(), 255 * 127 * k);
  EXPECT_EQ(got[0][1].item<int64_t>(), -255 * 127 * k);
}

TEST(FewRowInt8, RejectsWhatItDoesNotTake) {
  REQUIRE_VNNI();
  const FewRowWeights packed = pack_few_row_weights(torch::zeros({8, 32}, torch::kChar));
  EXPECT_THROW(few_row_product(torch::zeros({kFewRows + 1, 32}, torch::kByte), packed), Error);
  EXPECT_THROW(few_row_product(torch::zeros({2, 31}, torch::kByte), packed), Error);
  EXPECT_THROW(few_row_product(torch::zeros({2, 32}, torch::kFloat), packed), Error);
  EXPECT_THROW(pack_few_row_weights(torch::zeros({8, 32})), Error);
}

// PackedLinear's int8 on few rows (the kernel) equals the same rows inside a call of many (oneDNN):
// both quantise each call's input over its own range, so the rows share one range by repetition.
TEST(FewRowInt8, PackedLinearFewRowsMatchManyRows) {
  REQUIRE_VNNI();
  if (!int8_full_range()) GTEST_SKIP() << "oneDNN is capped below VNNI";
  torch::manual_seed(12);
  torch::NoGradGuard no_grad;
  const torch::Tensor w = torch::randn({70, 515}) * 0.05, b = torch::randn({70});
  PackedLinear packed(w, b, LinearPrecision::kInt8);
  for (bool signed_input : {false, true}) {
    const torch::Tensor x = signed_input ? torch::randn({10, 515}) : torch::rand({10, 515});
    const torch::Tensor few = packed.forward(x);                                    // 10 rows: the kernel
    const torch::Tensor many = packed.forward(x.repeat({3, 1})).narrow(0, 0, 10);  // 30 rows: oneDNN
    EXPECT_LE((few - many).abs().max().item<double>(), 1e-4 * many.abs().max().item<double>()) << signed_input;
  }
}

}  // namespace
}  // namespace toi::model
