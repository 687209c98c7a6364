// int8 backbones (model/int8_backbone.h): maps within a bound of fp32 on the real torchvision
// weights, deterministic calibration ranges, 7-bit activations, the net's int8 switch.
#include <ATen/core/dispatch/Dispatcher.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <tuple>

#include "core/error.h"
#include "model/backbone.h"
#include "model/importance_net.h"
#include "model/int8_backbone.h"
#include "model/weights.h"
#include "model_test_util.h"
#include "test_util.h"

namespace toi::model {
namespace {

std::string torch_file(const std::string& name) { return test::shared("torch/" + name); }

// Image-like inputs ImageNet-normalised, as a backbone sees them: [K, 3, S, S].
torch::Tensor normalised_images(int64_t k, int64_t s, uint64_t seed) {
  torch::manual_seed(seed);
  torch::Tensor images = torch::rand({k, 3, s / 8, s / 8});
  images = torch::nn::functional::interpolate(
      images, torch::nn::functional::InterpolateFuncOptions().size(std::vector<int64_t>{s, s}).mode(torch::kBilinear).align_corners(false));
  return ImportanceNetImpl::normalise(images.clamp(0, 1));
}

// max |int8 - fp32| / max |fp32| of the maps of `x`.
double relative_error(ResNet18BackboneImpl& fp32, const Int8Backbone& int8, const torch::Tensor& x) {
  torch::NoGradGuard no_grad;
  const torch::Tensor ref = fp32.forward(x), got = int8.forward(x);
  EXPECT_EQ(got.sizes(), ref.sizes());
  return (got - ref).abs().max().item<double>() / ref.abs().max().item<double>();
}

double cosine(const torch::Tensor& a, const torch::Tensor& b) {
  return torch::nn::functional::cosine_similarity(a.flatten().unsqueeze(0), b.flatten().unsqueeze(0)).item<double>();
}

class RealDataInt8Backbone : public ::testing::Test {
 protected:
  void SetUp() override {
    TOI_REQUIRE_SHARED_DATA();
    load_torchvision_resnet18(torch_file("resnet18_w8_torchvision_names.pth"), *backbone_);
    backbone_->eval();
    record_ranges(*backbone_, normalised_images(16, 64, 1), ranges_);
  }
  ResNet18Backbone backbone_{8};
  BackboneRanges ranges_;
};

TEST_F(RealDataInt8Backbone, MapsStayWithinTheBoundOfFp32OnHeldOutImages) {
  const torch::Tensor held_out = normalised_images(8, 64, 2);
  for (bool full_range : {true, false}) {
    const Int8Backbone int8(*backbone_, ranges_, full_range);
    const double err = relative_error(*backbone_, int8, held_out);
    torch::NoGradGuard no_grad;
    const double cos = cosine(int8.forward(held_out), backbone_->forward(held_out));
    // Bound documented in docs/inference.md ("int8 backbones"): measured 0.008 (8 bit) and 0.014
    // (7 bit) on AVX-512 VNNI; 0.014 for both under ONEDNN_MAX_CPU_ISA=AVX2.
    EXPECT_LT(err, full_range ? 0.03 : 0.04) << "full_range " << full_range;
    EXPECT_GT(cos, full_range ? 0.9995 : 0.999) << "full_range " << full_range;
  }
}

TEST_F(RealDataInt8Backbone, ReproducesPyTorchLayer4OnTheForwardCheckInput) {
  const StateDict check = read_state_dict_file(torch_file("resnet18_w8_forward_check.pt"));
  const Int8Backbone int8(*backbone_, ranges_, int8_full_range());
  torch::NoGradGuard no_grad;
  const torch::Tensor got = int8.forward(check.at("input")), ref = check.at("layer4");
  EXPECT_GT(cosine(got, ref), 0.99);
}

TEST_F(RealDataInt8Backbone, CalibrationIsDeterministicAndOrderIndependentOfBatches) {
  BackboneRanges again, split;
  record_ranges(*backbone_, normalised_images(16, 64, 1), again);
  const torch::Tensor images = normalised_images(16, 64, 1);
  record_ranges(*backbone_, images.narrow(0, 0, 7), split);
  record_ranges(*backbone_, images.narrow(0, 7, 9), split);
  ASSERT_EQ(again.size(), 29u);
  for (size_t i = 0; i < ranges_.size(); ++i) {
    EXPECT_EQ(again[i].lo, ranges_[i].lo) << i;
    EXPECT_EQ(again[i].hi, ranges_[i].hi) << i;
    EXPECT_NEAR(split[i].hi, ranges_[i].hi, 1e-5 * std::abs(ranges_[i].hi)) << i;
    EXPECT_LE(ranges_[i].lo, 0.0f);
    EXPECT_GT(ranges_[i].hi, 0.0f);
  }
  EXPECT_LT(ranges_[0].lo, 0.0f);  // the normalised input is signed
  EXPECT_EQ(ranges_[1].lo, 0.0f);  // after the stem's ReLU
}

// The fused input quantisation equals LibTorch's clamp + quantize_per_tensor to the bit, from a
// contiguous and a channels-last input, 255 and 127 levels, with values on the rounding ties.
TEST(Int8Backbone, InputQuantisationIsLibTorchsToTheBit) {
  torch::manual_seed(3);
  torch::Tensor x = torch::randn({2, 3, 37, 41}) * 2.5;
  const float lo = -2.1f, hi = 2.6f;
  for (const auto& [scale, zero_point] : {std::pair<double, int64_t>{(hi - lo) / 255.0, 115},
                                          std::pair<double, int64_t>{(hi - lo) / 127.0, 57}}) {
    torch::Tensor ties = x.clone();  // every tenth value exactly halfway between two levels
    ties.view(-1).slice(0, 0, c10::nullopt, 10).copy_((torch::randint(-100, 100, {ties.numel() / 10 + 1}) + 0.5)
                                                          .slice(0, 0, (ties.numel() + 9) / 10) * scale);
    for (const torch::Tensor& in : {ties, ties.contiguous(at::MemoryFormat::ChannelsLast)}) {
      const torch::Tensor ours = quantise_input(in, lo, hi, scale, zero_point);
      const torch::Tensor theirs = torch::quantize_per_tensor(in.clamp(lo, hi), scale, zero_point, torch::kQUInt8);
      EXPECT_TRUE(ours.is_contiguous(at::MemoryFormat::ChannelsLast));
      EXPECT_EQ(ours.q_scale(), scale);
      EXPECT_EQ(ours.q_zero_point(), zero_point);
      EXPECT_TRUE(torch::equal(ours.int_repr(), theirs.int_repr())) << "scale " << scale;
    }
  }
}

// u8 channels-last maps of shape [k, c, h, w] with every level, at (scale, zero_point).
torch::Tensor quantised_maps(int64_t k, int64_t c, int64_t h, int64_t w, double scale, int64_t zero_point) {
  torch::Tensor levels = torch::randint(0, 256, {k, c, h, w}).to(torch::kFloat);
  return torch::quantize_per_tensor((levels - zero_point) * scale, scale, zero_point, torch::kQUInt8)
      .contiguous(at::MemoryFormat::ChannelsLast);
}

TEST(Int8Backbone, ResidualAddReluIsLibTorchsToTheBit) {
  torch::manual_seed(5);
  static auto theirs = c10::Dispatcher::singleton()
                           .findSchemaOrThrow("quantized::add_relu", "")
                           .typed<at::Tensor(at::Tensor, at::Tensor, double, int64_t)>();
  // A conv2 output (asymmetric) plus a block input (after a ReLU) or a downsample (asymmetric),
  // into a ReLU output; the shapes of layer1 and layer4 at 320 x 320, and one not a multiple of 16.
  for (const auto& [c, h, w] : {std::tuple<int64_t, int64_t, int64_t>{64, 80, 80}, {512, 10, 10}, {3, 7, 5}}) {
    for (const int64_t identity_zero_point : {0, 131}) {
      const torch::Tensor y = quantised_maps(1, c, h, w, 0.0137, 118);
      const torch::Tensor identity = quantised_maps(1, c, h, w, 0.0211, identity_zero_point);
      const torch::Tensor ours = residual_add_relu(y, identity, 0.0173, 0);
      const torch::Tensor expected = theirs.call(y, identity, 0.0173, 0);
      EXPECT_TRUE(ours.is_contiguous(at::MemoryFormat::ChannelsLast));
      EXPECT_EQ(ours.q_scale(), 0.0173);
      EXPECT_EQ(ours.q_zero_point(), 0);
      if (y.numel() % 64 == 0) {  // LibTorch's own scalar tail rounds otherwise (not the vector form)
        EXPECT_TRUE(torch::equal(ours.int_repr(), expected.int_repr())) << c << " channels";
      } else {
        EXPECT_LE((ours.int_repr().to(torch::kInt) - expected.int_repr().to(torch::kInt)).abs().max().item<int>(), 1);
      }
    }
  }
}

TEST(Int8Backbone, StemMaxPoolIsLibTorchs) {
  torch::manual_seed(7);
  // The stem's output at 320 x 320; odd sizes and channels that are not a multiple of 64.
  for (const auto& [k, c, h, w] : {std::tuple<int64_t, int64_t, int64_t, int64_t>{1, 64, 160, 160}, {2, 80, 9, 7},
                                    {1, 8, 2, 1}}) {
    const torch::Tensor q = quantised_maps(k, c, h, w, 0.031, 0);
    const torch::Tensor ours = max_pool_stem(q);
    const torch::Tensor expected = torch::max_pool2d(q, {3, 3}, {2, 2}, {1, 1}, {1, 1});
    ASSERT_EQ(ours.sizes(), expected.sizes());
    EXPECT_TRUE(ours.is_contiguous(at::MemoryFormat::ChannelsLast));
    EXPECT_EQ(ours.q_scale(), q.q_scale());
    EXPECT_TRUE(torch::equal(ours.int_repr(), expected.int_repr())) << c << " x " << h << " x " << w;
  }
}

TEST(Int8Backbone, DequantisedPlanesAreLibTorchsToTheBit) {
  torch::manual_seed(6);
  for (const int64_t zero_point : {0, 77}) {
    const torch::Tensor q = quantised_maps(2, 512, 10, 10, 0.0291, zero_point);
    const torch::Tensor ours = dequantise_to_planes(q);
    EXPECT_TRUE(ours.is_contiguous());
    EXPECT_EQ(ours.scalar_type(), torch::kFloat);
    if (zero_point == 0) {  // the backbones' output (after a ReLU): one product, no rounding apart
      EXPECT_TRUE(torch::equal(ours, q.dequantize().contiguous()));
    } else {
      EXPECT_TRUE(torch::allclose(ours, q.dequantize().contiguous(), 0, 1e-6));
    }
  }
}

TEST(Int8Backbone, RefusesRangesOfAnotherGraph) {
  ResNet18Backbone backbone(8);
  backbone->eval();
  try {
    Int8Backbone int8(*backbone, BackboneRanges(5), true);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("toi calibrate"), std::string::npos) << e.what();
  }
}

// The tiny config's network (seed 3) in eval mode.
ImportanceNet tiny_eval_net() {
  torch::manual_seed(3);
  ImportanceNet net(tiny_config());
  net->eval();
  return net;
}

// Every backbone's activation ranges over `images` [K, 3, S, S] in [0, 1].
std::map<BackboneKind, BackboneRanges> ranges_of(ImportanceNet& net, const torch::Tensor& images) {
  std::map<BackboneKind, BackboneRanges> ranges;
  for (auto kind : {BackboneKind::kFrame, BackboneKind::kFlow, BackboneKind::kSemantic})
    if (net->backbone(kind)) record_ranges(*net->backbone(kind), ImportanceNetImpl::normalise(images), ranges[kind]);
  return ranges;
}

TEST(Int8Backbone, NetworkSwitchesBetweenInt8AndExactFp32Maps) {
  ImportanceNet net = tiny_eval_net();
  const ModelConfig& config = net->config();
  torch::NoGradGuard no_grad;
  torch::manual_seed(4);
  const torch::Tensor images = torch::rand({3, 3, config.input_size, config.input_size});
  const torch::Tensor fp32 = net->backbone_maps(BackboneKind::kFrame, images);
  std::map<BackboneKind, BackboneRanges> ranges = ranges_of(net, images);
  net->set_int8_backbones(ranges, true);
  ASSERT_TRUE(net->has_int8_backbones());
  const torch::Tensor int8 = net->backbone_maps(BackboneKind::kFrame, images);
  EXPECT_FALSE(torch::equal(int8, fp32));
  EXPECT_GT(cosine(int8, fp32), 0.99);
  // The signature (part of the frozen-map cache key) tells apart ranges that differ in one bit.
  const std::string signature = net->int8_signature();
  auto nudged = ranges;
  nudged[BackboneKind::kFrame][5].hi = std::nextafter(nudged[BackboneKind::kFrame][5].hi, 1e9f);
  net->set_int8_backbones(nudged, true);
  EXPECT_NE(net->int8_signature(), signature);
  net->clear_int8_backbones();
  EXPECT_TRUE(net->int8_signature().empty());
  EXPECT_TRUE(torch::equal(net->backbone_maps(BackboneKind::kFrame, images), fp32));
  ranges.erase(BackboneKind::kFlow);
  EXPECT_THROW(net->set_int8_backbones(ranges, true), Error);
}

// 8-bit images read as bytes give the maps of their floats / 255, to the bit, through the fp32
// backbones and through the int8 table (every level of every channel appears).
TEST(Int8Backbone, RgbBytesGiveTheMapsOfTheirFloats) {
  ImportanceNet net = tiny_eval_net();
  const ModelConfig& config = net->config();
  torch::NoGradGuard no_grad;
  torch::manual_seed(8);
  const int64_t s = config.input_size;
  const torch::Tensor rgb = torch::randint(0, 256, {2, s, s, 3}).to(torch::kByte);
  torch::Tensor floats = torch::empty({2, 3, s, s});  // what run::rgb_to_chw_float makes: level / 255.0f
  const auto bytes = rgb.accessor<uint8_t, 4>();
  auto out = floats.accessor<float, 4>();
  for (int64_t k = 0; k < 2; ++k)
    for (int64_t y = 0; y < s; ++y)
      for (int64_t x = 0; x < s; ++x)
        for (int64_t c = 0; c < 3; ++c) out[k][c][y][x] = static_cast<float>(bytes[k][y][x][c]) / 255.0f;
  EXPECT_TRUE(torch::equal(net->backbone_maps_rgb(BackboneKind::kFrame, rgb),
                           net->backbone_maps(BackboneKind::kFrame, floats)));
  net->set_int8_backbones(ranges_of(net, floats.narrow(0, 0, 1)), true);  // one image's: the other's levels are clamped
  const torch::Tensor int8 = net->backbone_maps(BackboneKind::kFrame, floats);
  EXPECT_TRUE(torch::equal(net->backbone_maps_rgb(BackboneKind::kFrame, rgb), int8));
  EXPECT_TRUE(torch::equal(net->backbone_maps_rgb(BackboneKind::kFrame, rgb.narrow(0, 1, 1)), int8.narrow(0, 1, 1)));
  EXPECT_THROW(net->backbone_maps_rgb(BackboneKind::kFrame, rgb.to(torch::kFloat)), Error);
}

}  // namespace
}  // namespace toi::model
