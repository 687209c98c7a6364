// ROI pooling against hand-computed torchvision.ops.roi_pool results.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "model/roi_pool.h"

namespace toi::model {
namespace {

torch::Tensor grid4() { return torch::arange(16, torch::kFloat).view({1, 1, 4, 4}); }  // value = 4 y + x

TEST(RoiPool, MaxMatchesTorchvisionBins) {
  torch::Tensor boxes = torch::tensor({{0.f, 0.f, 3.f, 3.f}, {1.f, 1.f, 2.f, 2.f}, {2.f, 2.f, 5.f, 5.f}});
  torch::Tensor maps = grid4().expand({3, 1, 4, 4});
  torch::Tensor out = roi_pool(maps, boxes, {}, 2, 1.0, "max");
  // Whole map: quadrant maxima. 2 x 2 region: each cell. Beyond the map: bins outside are empty (0).
  EXPECT_TRUE(torch::equal(out[0][0], torch::tensor({{5.f, 7.f}, {13.f, 15.f}}))) << out[0][0];
  EXPECT_TRUE(torch::equal(out[1][0], torch::tensor({{5.f, 6.f}, {9.f, 10.f}}))) << out[1][0];
  EXPECT_TRUE(torch::equal(out[2][0], torch::tensor({{15.f, 0.f}, {0.f, 0.f}}))) << out[2][0];
}

TEST(RoiPool, ScaleRoundsAndBinsOverlapLikeTorchvision) {
  // Box (0, 0)-(60, 90) at scale 1/32: cells x [0, round(1.875) = 2], y [0, round(2.8125) = 3];
  // 3 columns into 2 bins: [0, 2) and [1, 3); 4 rows into 2 bins: [0, 2) and [2, 4).
  torch::Tensor out = roi_pool(grid4(), torch::tensor({{0.f, 0.f, 60.f, 90.f}}), {}, 2, 1.0 / 32, "max");
  EXPECT_TRUE(torch::equal(out[0][0], torch::tensor({{5.f, 6.f}, {13.f, 14.f}}))) << out[0][0];
}

TEST(RoiPool, MapIndexSelectsTheMapAndGradientsReachOneCellPerBin) {
  torch::Tensor maps = torch::stack({grid4()[0], -grid4()[0]}).requires_grad_(true);  // [2, 1, 4, 4]
  torch::Tensor boxes = torch::tensor({{0.f, 0.f, 3.f, 3.f}, {0.f, 0.f, 3.f, 3.f}});
  torch::Tensor out = roi_pool(maps, boxes, torch::tensor({1, 0}, torch::kLong), 2, 1.0, "max");
  EXPECT_TRUE(torch::equal(out[1][0], torch::tensor({{5.f, 7.f}, {13.f, 15.f}})));
  EXPECT_TRUE(torch::equal(out[0][0], torch::tensor({{0.f, -2.f}, {-8.f, -10.f}})));
  out.sum().backward();
  EXPECT_EQ(maps.grad().sum().item<float>(), 8.0f);
  EXPECT_EQ(maps.grad()[0][0][3][3].item<float>(), 1.0f);
}

TEST(RoiPool, AlignIsBilinearAndDifferentiable) {
  // A linear ramp is reproduced exactly by bilinear sampling: value at x = x (cell centres).
  torch::Tensor ramp = torch::arange(8, torch::kFloat).view({1, 1, 1, 8}).expand({1, 1, 8, 8}).contiguous();
  ramp.requires_grad_(true);
  torch::Tensor out = roi_pool(ramp, torch::tensor({{1.f, 1.f, 5.f, 5.f}}), {}, 2, 1.0, "align");
  // Aligned: box [0.5, 4.5) in cell coordinates, bins of width 2, sample points at 1, 2 | 3, 4.
  EXPECT_NEAR(out[0][0][0][0].item<float>(), 1.5f, 1e-5);
  EXPECT_NEAR(out[0][0][0][1].item<float>(), 3.5f, 1e-5);
  out.sum().backward();
  EXPECT_NEAR(ramp.grad().sum().item<float>(), 4.0f, 1e-5);
}

}  // namespace
}  // namespace toi::model
