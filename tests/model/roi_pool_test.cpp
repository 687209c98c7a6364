// ROI pooling against hand-computed torchvision.ops.roi_pool results.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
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

// torchvision's roi_pool CPU kernel, transcribed literally (one box, one channel at a time).
torch::Tensor reference_roi_max(const torch::Tensor& maps, const torch::Tensor& boxes,
                                const torch::Tensor& map_index, int64_t r, double scale) {
  const int64_t k = boxes.size(0), c = maps.size(1), h = maps.size(2), w = maps.size(3);
  torch::Tensor out = torch::zeros({k, c, r, r});
  auto m = maps.accessor<float, 4>();
  auto b = boxes.accessor<float, 2>();
  auto o = out.accessor<float, 4>();
  for (int64_t i = 0; i < k; ++i) {
    const int64_t x1 = std::lround(b[i][0] * scale), y1 = std::lround(b[i][1] * scale);
    const int64_t x2 = std::lround(b[i][2] * scale), y2 = std::lround(b[i][3] * scale);
    const double bin_w = static_cast<double>(std::max<int64_t>(x2 - x1 + 1, 1)) / r;
    const double bin_h = static_cast<double>(std::max<int64_t>(y2 - y1 + 1, 1)) / r;
    const int64_t map = map_index[i].item<int64_t>();
    for (int64_t ch = 0; ch < c; ++ch)
      for (int64_t py = 0; py < r; ++py)
        for (int64_t px = 0; px < r; ++px) {
          const int64_t hs = std::clamp<int64_t>(static_cast<int64_t>(std::floor(py * bin_h)) + y1, 0, h);
          const int64_t he = std::clamp<int64_t>(static_cast<int64_t>(std::ceil((py + 1) * bin_h)) + y1, 0, h);
          const int64_t ws = std::clamp<int64_t>(static_cast<int64_t>(std::floor(px * bin_w)) + x1, 0, w);
          const int64_t we = std::clamp<int64_t>(static_cast<int64_t>(std::ceil((px + 1) * bin_w)) + x1, 0, w);
          float best = -std::numeric_limits<float>::max();
          bool any = false;
          for (int64_t y = hs; y < he; ++y)
            for (int64_t x = ws; x < we; ++x) {
              best = std::max(best, m[map][ch][y][x]);
              any = true;
            }
          o[i][ch][py][px] = any ? best : 0.0f;
        }
  }
  return out;
}

TEST(RoiPool, MaxEqualsTorchvisionOnRandomBoxesAndSendsEachGradientToItsMax) {
  torch::manual_seed(11);
  const int64_t maps_count = 3, c = 5, cells = 10, r = 10, k = 40;
  const torch::Tensor maps = torch::randn({maps_count, c, cells, cells});
  // Boxes in a 320 px image at scale 1/32, some hanging over the border or tiny.
  const torch::Tensor lo = torch::rand({k, 2}) * 360.0 - 30.0;
  const torch::Tensor boxes = torch::cat({lo, lo + torch::rand({k, 2}) * 200.0}, 1);
  const torch::Tensor map_index = torch::randint(maps_count, {k}, torch::kLong);
  torch::Tensor x = maps.clone().requires_grad_(true);
  torch::Tensor out = roi_pool(x, boxes, map_index, r, 1.0 / 32, "max");
  EXPECT_TRUE(torch::equal(out.detach(), reference_roi_max(maps, boxes, map_index, r, 1.0 / 32)));
  // Gradient: every output cell adds its weight to the one map cell holding its value.
  const torch::Tensor weight = torch::rand_like(out);
  (out * weight).sum().backward();
  torch::Tensor expected = torch::zeros_like(maps);
  auto e = expected.accessor<float, 4>();
  auto m = maps.accessor<float, 4>();
  const torch::Tensor pooled = out.detach();
  auto o = pooled.accessor<float, 4>();
  auto wt = weight.accessor<float, 4>();
  for (int64_t i = 0; i < k; ++i)
    for (int64_t ch = 0; ch < c; ++ch)
      for (int64_t p = 0; p < r * r; ++p) {
        const int64_t map = map_index[i].item<int64_t>();
        for (int64_t cell = 0; cell < cells * cells; ++cell)
          if (m[map][ch][cell / cells][cell % cells] == o[i][ch][p / r][p % r] && o[i][ch][p / r][p % r] != 0.0f) {
            e[map][ch][cell / cells][cell % cells] += wt[i][ch][p / r][p % r];
            break;
          }
      }
  EXPECT_LE((x.grad() - expected).abs().max().item<float>(), 1e-5);
}

// Inference pools every channel of a bin at once (no argmax); training plane by plane with the
// argmax. Both give the reference's values to the bit: channel counts past whole vectors, maps in
// either memory format, boxes over the border (empty bins), ties from rounded values.
TEST(RoiPool, InferenceEqualsTheTrainingPathToTheBit) {
  torch::manual_seed(12);
  const int64_t maps_count = 2, c = 37, cells = 10, r = 10, k = 25;
  const torch::Tensor lo = torch::rand({k, 2}) * 360.0 - 30.0;
  const torch::Tensor boxes = torch::cat({lo, lo + torch::rand({k, 2}) * 200.0}, 1);
  const torch::Tensor map_index = torch::randint(maps_count, {k}, torch::kLong);
  for (const bool channels_last : {false, true}) {
    torch::Tensor maps = (torch::randn({maps_count, c, cells, cells}) * 4).round();  // ties
    if (channels_last) maps = maps.contiguous(at::MemoryFormat::ChannelsLast);
    torch::Tensor inference;
    {
      torch::NoGradGuard no_grad;
      inference = roi_pool(maps, boxes, map_index, r, 1.0 / 32, "max");
    }
    const torch::Tensor training = roi_pool(maps.clone().requires_grad_(true), boxes, map_index, r, 1.0 / 32, "max");
    EXPECT_TRUE(torch::equal(inference, training.detach())) << channels_last;
    EXPECT_TRUE(torch::equal(inference, reference_roi_max(maps.contiguous(), boxes, map_index, r, 1.0 / 32)))
        << channels_last;
  }
}

TEST(RoiPool, MaxKeepsTheDtypeAndRejectsABadMapIndex) {
  const torch::Tensor maps = torch::randn({2, 3, 10, 10});
  const torch::Tensor boxes = torch::tensor({{10.f, 20.f, 200.f, 150.f}});
  const torch::Tensor out = roi_pool(maps.to(torch::kBFloat16), boxes, torch::tensor({1}, torch::kLong), 4, 1.0 / 32);
  EXPECT_EQ(out.scalar_type(), torch::kBFloat16);
  const torch::Tensor ref = roi_pool(maps.to(torch::kBFloat16).to(torch::kFloat), boxes, torch::tensor({1}, torch::kLong), 4, 1.0 / 32);
  EXPECT_TRUE(torch::equal(out.to(torch::kFloat), ref));
  EXPECT_THROW(roi_pool(maps, boxes, torch::tensor({2}, torch::kLong), 4, 1.0 / 32), Error);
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
