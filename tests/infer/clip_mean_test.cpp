// The cache's means over T against ATen's add_ then div, to the bit: both value types, both
// paths, row lengths below, at and past whole blocks of 16 and 32 values, one row or many.
#include "infer/clip_mean.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace toi::infer {
namespace {

// rows [n * T] of d values -> [n, d]: acc = row 0, acc += row t in t order, acc / T.
torch::Tensor aten_mean(const std::vector<torch::Tensor>& rows, int64_t n, int T) {
  std::vector<torch::Tensor> out;
  for (int64_t o = 0; o < n; ++o) {
    torch::Tensor acc = rows[static_cast<size_t>(o * T)].to(torch::kFloat).clone();
    for (int t = 1; t < T; ++t) acc.add_(rows[static_cast<size_t>(o * T + t)].to(torch::kFloat));
    out.push_back(acc.div_(static_cast<double>(T)));
  }
  return torch::stack(out);
}

TEST(ClipMean, BothPathsEqualATenToTheBit) {
  torch::manual_seed(3);
  for (const RowType type : {RowType::kFp32, RowType::kBf16}) {
    for (const int64_t d : {1, 15, 16, 17, 31, 32, 33, 100, 5000}) {
      for (const int T : {1, 2, 16}) {
        const int64_t n = 3;
        std::vector<torch::Tensor> rows;
        std::vector<const void*> pointers;
        for (int64_t r = 0; r < n * T; ++r) {
          const torch::Tensor row = torch::randn({d}) * 10;
          rows.push_back(type == RowType::kBf16 ? row.to(torch::kBFloat16) : row);
          pointers.push_back(rows.back().data_ptr());
        }
        const torch::Tensor expected = aten_mean(rows, n, T);
        torch::Tensor fast = torch::empty({n, d}), portable = torch::empty({n, d});
        mean_over_t(pointers, n, T, d, type, fast.data_ptr<float>());
        mean_over_t_portable(pointers, n, T, d, type, portable.data_ptr<float>());
        const std::string what = (type == RowType::kBf16 ? "bf16" : "fp32") + std::string(", d ") + std::to_string(d) +
                                 ", T " + std::to_string(T);
        EXPECT_TRUE(torch::equal(fast, expected)) << what;
        EXPECT_TRUE(torch::equal(portable, expected)) << what;
      }
    }
  }
}

}  // namespace
}  // namespace toi::infer
