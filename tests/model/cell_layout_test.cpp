// The spatial MHSA's rows from the ROI features: the AVX-512 and the portable blocked pass
// against LibTorch's cat and permute, to the bit, for channel counts that are and are not whole
// blocks of 16 and cell counts below, at and past one block (the paper's 10 x 10 leaves 4).
#include "model/cell_layout.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"

namespace toi::model {
namespace {

torch::Tensor reference(const torch::Tensor& frame, const torch::Tensor& flow) {
  return torch::cat({frame, flow}, 1).flatten(2).permute({2, 0, 1}).contiguous();
}

TEST(CellLayout, BothPassesEqualLibTorchsCatAndPermute) {
  torch::manual_seed(3);
  for (auto [v, c, r] : std::vector<std::tuple<int64_t, int64_t, int64_t>>{
           {3, 48, 10}, {2, 40, 10}, {1, 16, 4}, {4, 32, 3}, {2, 7, 5}, {10, 512, 10}}) {
    const torch::Tensor frame = torch::randn({v, c, r, r}), flow = torch::randn({v, c, r, r});
    const torch::Tensor want = reference(frame, flow);
    const torch::Tensor fast = cells_first(frame, flow), portable = cells_first_portable(frame, flow);
    ASSERT_EQ(fast.sizes(), want.sizes());
    EXPECT_TRUE(torch::equal(fast, want)) << v << " x " << c << " x " << r;
    EXPECT_TRUE(torch::equal(portable, want)) << v << " x " << c << " x " << r;
  }
}

TEST(CellLayout, NonContiguousAndOtherDtypes) {
  const torch::Tensor frame = torch::randn({2, 16, 4, 4}).transpose(2, 3), flow = torch::randn({2, 16, 4, 4});
  EXPECT_TRUE(torch::equal(cells_first(frame, flow), reference(frame, flow)));
  const torch::Tensor f16 = frame.to(torch::kBFloat16), g16 = flow.to(torch::kBFloat16);
  EXPECT_TRUE(torch::equal(cells_first(f16, g16), reference(f16, g16)));
}

TEST(CellLayout, MismatchedShapesAreRefused) {
  EXPECT_THROW(cells_first(torch::zeros({2, 16, 4, 4}), torch::zeros({2, 16, 3, 3})), Error);
  EXPECT_THROW(cells_first_portable(torch::zeros({2, 16, 4, 4}, torch::kBFloat16), torch::zeros({2, 16, 4, 4})), Error);
}

}  // namespace
}  // namespace toi::model
