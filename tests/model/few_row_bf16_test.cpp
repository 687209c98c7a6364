// The few-row bf16 kernel (the LSTM recurrences of the reduced-precision heads): against the
// exact product of the bf16-rounded operands for every row count it takes, output counts that are
// not whole blocks or pairs of blocks, odd input counts, strided rows, bias and the added term;
// against oneDNN's bf16 inner product (PackedLinear kBf16) at the LSTM's shapes; and the LSTM's
// bf16 steps in blocks of rows equal to the same rows alone.
#include "model/few_row_bf16.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"
#include "model/lstm.h"
#include "model/onednn_gemm.h"
#include "model/packed_linear.h"

namespace toi::model {
namespace {

#define REQUIRE_BF16()                                                               \
  if (!few_row_bf16_available()) GTEST_SKIP() << "this CPU has no AVX-512 BF16"

torch::Tensor rounded(const torch::Tensor& x) { return x.to(torch::kBFloat16).to(torch::kDouble); }

TEST(FewRowBf16, EqualsTheProductOfTheRoundedOperands) {
  REQUIRE_BF16();
  torch::manual_seed(31);
  for (auto [n, k] : std::vector<std::pair<int64_t, int64_t>>{{1024, 256}, {37, 65}, {16, 2}, {48, 31}, {5, 1}}) {
    const torch::Tensor w = torch::randn({n, k}), bias = torch::randn({n});
    const FewRowBf16Weights packed = pack_few_row_bf16(w);
    for (int64_t m = 1; m <= kFewBf16Rows; ++m) {
      const torch::Tensor x = torch::randn({m, k + 3}).narrow(1, 1, k);  // strided rows
      const torch::Tensor add = torch::randn({m, n + 5});
      torch::Tensor out = torch::full({m, n + 2}, 7.0f);
      few_row_bf16_product(x.data_ptr<float>(), m, x.stride(0), packed, bias.data_ptr<float>(), add.data_ptr<float>(),
                           add.stride(0), out.data_ptr<float>(), out.stride(0));
      const torch::Tensor want = rounded(x).matmul(rounded(w).t()) + bias.to(torch::kDouble) +
                                 add.narrow(1, 0, n).to(torch::kDouble);
      const double scale = rounded(x).abs().matmul(rounded(w).abs().t()).max().item<double>() + 1.0;
      EXPECT_LT((out.narrow(1, 0, n).to(torch::kDouble) - want).abs().max().item<double>(), 1e-5 * scale)
          << n << " x " << k << ", " << m << " rows";
      EXPECT_TRUE(torch::equal(out.narrow(1, n, 2), torch::full({m, 2}, 7.0f))) << "wrote past N";
      // Without the added term.
      few_row_bf16_product(x.data_ptr<float>(), m, x.stride(0), packed, bias.data_ptr<float>(), nullptr, 0,
                           out.data_ptr<float>(), out.stride(0));
      const torch::Tensor plain = rounded(x).matmul(rounded(w).t()) + bias.to(torch::kDouble);
      EXPECT_LT((out.narrow(1, 0, n).to(torch::kDouble) - plain).abs().max().item<double>(), 1e-5 * scale);
    }
  }
}

TEST(FewRowBf16, AgreesWithOneDnnsBf16InnerProductAtTheLstmsShapes) {
  REQUIRE_BF16();
  set_gemm_backend(GemmBackend::kOneDnn);
  torch::manual_seed(32);
  torch::NoGradGuard no_grad;
  const torch::Tensor w = torch::randn({1024, 256}) * 0.06, bias = torch::randn({1024}) * 0.06;
  const FewRowBf16Weights packed = pack_few_row_bf16(w);
  PackedLinearCache onednn;
  for (int64_t m : {1, 10, 12}) {
    const torch::Tensor h = torch::rand({m, 256}) * 2 - 1;
    torch::Tensor out = torch::empty({m, 1024});
    few_row_bf16_product(h.data_ptr<float>(), m, 256, packed, bias.data_ptr<float>(), nullptr, 0, out.data_ptr<float>(),
                         1024);
    EXPECT_LT((out - onednn.linear(h, w, bias, LinearPrecision::kBf16)).abs().max().item<double>(), 1e-5) << m << " rows";
  }
}

TEST(FewRowBf16, LstmStepsInBlocksOfRowsEqualTheRowsAlone) {
  REQUIRE_BF16();
  set_gemm_backend(GemmBackend::kOneDnn);
  torch::manual_seed(33);
  torch::NoGradGuard no_grad;
  Lstm lstm(40, 32, 2);
  lstm->set_recurrent_precision(LinearPrecision::kBf16);
  const torch::Tensor projection = torch::randn({30, 5, 128});  // 30 rows: blocks of 12, 12 and 6
  const torch::Tensor all = lstm->forward_projected(projection);
  for (int64_t r0 : {0, 12, 24}) {
    const int64_t rows = std::min<int64_t>(12, 30 - r0);
    const torch::Tensor alone = lstm->forward_projected(projection.narrow(0, r0, rows).contiguous());
    EXPECT_LT((all.narrow(0, r0, rows) - alone).abs().max().item<double>(), 1e-6) << "rows from " << r0;
  }
  lstm->set_recurrent_precision(LinearPrecision::kFp32);
  EXPECT_LT((lstm->forward_projected(projection) - all).abs().max().item<double>(), 0.02) << "bf16 stays near fp32";
}

TEST(FewRowBf16, RowCountsOutsideTheKernelAreRefused) {
  REQUIRE_BF16();
  const FewRowBf16Weights packed = pack_few_row_bf16(torch::randn({16, 4}));
  std::vector<float> x(4 * 13), bias(16), out(16 * 13);
  EXPECT_THROW(few_row_bf16_product(x.data(), 0, 4, packed, bias.data(), nullptr, 0, out.data(), 16), Error);
  EXPECT_THROW(few_row_bf16_product(x.data(), 13, 4, packed, bias.data(), nullptr, 0, out.data(), 16), Error);
  EXPECT_THROW(pack_few_row_bf16(torch::zeros({4}, torch::kFloat)), Error);
}

}  // namespace
}  // namespace toi::model
