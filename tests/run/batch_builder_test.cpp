// data::Clip -> model::ClipBatch: box scaling, padding, labels, lanes and E without a cache.
#include "run/batch_builder.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "core/error.h"

namespace toi::run {
namespace {

// The one-pass conversion equals LibTorch's permute + to(float) + div(255) to the bit, on a frame
// that is not square and on a region of a larger image (rows not continuous).
TEST(RgbToChwFloat, EqualsLibTorchsConversionToTheBit) {
  cv::Mat big(40, 70, CV_8UC3);
  cv::randu(big, 0, 256);
  for (const cv::Mat& rgb : {big, big(cv::Rect(5, 3, 33, 21))}) {
    const cv::Mat dense = rgb.clone();
    const torch::Tensor theirs =
        torch::from_blob(dense.data, {dense.rows, dense.cols, 3}, torch::kUInt8).permute({2, 0, 1}).to(torch::kFloat).div_(255.0f);
    const torch::Tensor ours = rgb_to_chw_float(rgb);
    EXPECT_TRUE(ours.is_contiguous());
    EXPECT_TRUE(torch::equal(ours, theirs)) << rgb.cols << "x" << rgb.rows;
  }
  EXPECT_THROW(rgb_to_chw_float(cv::Mat(4, 4, CV_8UC1)), Error);
}

data::Drive drive(const std::string& id, int width, int height) {
  data::Drive d;
  d.id = id;
  d.image_width = width;
  d.image_height = height;
  return d;
}

data::Clip clip(const std::string& drive_id, int end_frame, int objects, double yaw) {
  data::Clip c;
  c.drive_id = drive_id;
  c.end_frame = end_frame;
  c.frames = {end_frame - 1, end_frame};
  c.yaw_rate_deg_s = yaw;
  for (int j = 0; j < objects; ++j) {
    data::ClipObject o;
    o.obj_id = 10 + j;
    o.label = j % 2;
    o.boxes = {{100.0f + j, 50.0f, 200.0f + j, 150.0f}, {124.2f, 37.5f, 248.4f, 75.0f}};
    o.observed = {true, true};
    c.objects.push_back(o);
  }
  return c;
}

model::ModelConfig config() {
  model::ModelConfig m;
  m.input_size = 320;
  m.image_free = true;
  return m;
}

TEST(BatchBuilder, ScalesBoxesPerDriveAndPads) {
  const std::vector<data::Drive> drives = {drive("0001", 1242, 375), drive("0002", 640, 320)};
  BatchBuilder builder(config(), drives, nullptr);
  const data::Clip a = clip("0001", 5, 3, 2.5), b = clip("0002", 9, 1, -1.0);
  const TrainBatch batch = builder.build({&a, &b}, InputNeeds{});
  const auto& in = batch.inputs;
  ASSERT_EQ(in.boxes.sizes(), (std::vector<int64_t>{2, 3, 2, 4}));
  // Drive 0001: x * 320 / 1242, y * 320 / 375.
  EXPECT_NEAR(in.boxes[0][0][0][0].item<float>(), 100.0f * 320 / 1242, 1e-4);
  EXPECT_NEAR(in.boxes[0][0][0][1].item<float>(), 50.0f * 320 / 375, 1e-4);
  EXPECT_NEAR(in.boxes[0][2][1][2].item<float>(), 248.4f * 320 / 1242, 1e-3);
  EXPECT_NEAR(in.boxes[0][2][1][3].item<float>(), 75.0f * 320 / 375, 1e-4);
  // Drive 0002: x * 0.5, y * 1.
  EXPECT_NEAR(in.boxes[1][0][0][0].item<float>(), 50.0f, 1e-4);
  EXPECT_NEAR(in.boxes[1][0][0][3].item<float>(), 150.0f, 1e-4);
  // Padding: clip b has one object of three slots.
  EXPECT_EQ(in.valid[0].sum().item<int64_t>(), 3);
  EXPECT_TRUE(in.valid[1][0].item<bool>());
  EXPECT_FALSE(in.valid[1][1].item<bool>());
  EXPECT_FALSE(in.valid[1][2].item<bool>());
  EXPECT_EQ(in.boxes[1][1].abs().sum().item<float>(), 0.0f);
  // Labels 0, 1, 0 / 0 and identities.
  EXPECT_EQ(batch.labels[0][1].item<float>(), 1.0f);
  EXPECT_EQ(batch.labels[0][2].item<float>(), 0.0f);
  ASSERT_EQ(batch.objects[0].size(), 3u);
  EXPECT_EQ(batch.objects[0][2].obj_id, 12);
  EXPECT_EQ(batch.objects[1][0].drive_id, "0002");
  EXPECT_EQ(batch.objects[1][0].frame, 9);
  EXPECT_EQ(batch.num_objects(), 4);
  // Without a cache: lanes zeros and absent; E per clip; no images.
  EXPECT_EQ(in.lanes.sizes(), (std::vector<int64_t>{2, 4, 10, 2}));
  EXPECT_EQ(in.lanes.abs().sum().item<float>(), 0.0f);
  EXPECT_FALSE(in.lane_valid.any().item<bool>());
  EXPECT_FLOAT_EQ(in.yaw_rate[0].item<float>(), 2.5f);
  EXPECT_FLOAT_EQ(in.yaw_rate[1].item<float>(), -1.0f);
  EXPECT_FALSE(in.frames.defined());
  EXPECT_FALSE(in.frame_maps.defined());
}

TEST(BatchBuilder, ObjectlessBatchKeepsOneSlot) {
  const std::vector<data::Drive> drives = {drive("0001", 1242, 375)};
  BatchBuilder builder(config(), drives, nullptr);
  const data::Clip a = clip("0001", 5, 0, 0.0);
  const TrainBatch batch = builder.build({&a}, InputNeeds{});
  EXPECT_EQ(batch.inputs.boxes.size(1), 1);
  EXPECT_FALSE(batch.inputs.valid.any().item<bool>());
}

TEST(BatchBuilder, RefusesImagesWithoutCacheAndUnknownDrives) {
  const std::vector<data::Drive> drives = {drive("0001", 1242, 375)};
  BatchBuilder builder(config(), drives, nullptr);
  const data::Clip a = clip("0001", 5, 1, 0.0), b = clip("0099", 5, 1, 0.0);
  InputNeeds images;
  images.frames = true;
  EXPECT_THROW(builder.build({&a}, images), Error);
  EXPECT_THROW(builder.build({&b}, InputNeeds{}), Error);
  EXPECT_THROW(builder.build({}, InputNeeds{}), Error);
}

}  // namespace
}  // namespace toi::run
