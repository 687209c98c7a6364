// The Table 2 baselines (src/model/baselines): shapes at the paper's sizes, padding, and a small
// overfit (16 constructed clips) through the shared network and the trainer's loss.
#include <gtest/gtest.h>

#include "model/baselines/baseline_head.h"
#include "model/importance_net.h"
#include "model/model_info.h"
#include "model_test_util.h"

namespace toi::model {
namespace {

const std::vector<std::string> kKinds = {"goal", "zhang", "li", "ohnbar_visual", "yolo"};

ModelConfig with_kind(ModelConfig c, const std::string& kind, bool image_free = false) {
  c.kind = kind;
  c.image_free = image_free;
  if (kind == "ohnbar_visual") c.box_features = 28;
  return c;
}

// A batch whose backbone maps are given (frozen mode): the heads at paper size without running
// 2T paper-size ResNet18s per clip.
ClipBatch maps_batch(const ModelConfig& c, int64_t b, int64_t n, int64_t t, const std::vector<int64_t>& valid) {
  ClipBatch batch = test::random_batch(c, b, n, t, valid, /*images=*/false);
  const int64_t ch = 8 * c.backbone_width, cells = c.input_size / 32;
  batch.frame_maps = torch::rand({b, t, ch, cells, cells});
  batch.flow_maps = torch::rand({b, t, ch, cells, cells});
  batch.semantic_maps = torch::rand({b, ch, cells, cells});
  batch.speed = torch::rand({b}) * 10;
  batch.future_yaw_rate = torch::randn({b, c.future_frames}) * 4;
  batch.future_speed = torch::rand({b, c.future_frames}) * 10;
  return batch;
}

class PaperSize : public ::testing::TestWithParam<std::string> {};

TEST_P(PaperSize, ShapesPaddingAndModelInfo) {
  torch::manual_seed(0);
  const ModelConfig c = with_kind(test::config_file("paper.yaml").model, GetParam());
  const int64_t t = test::config_file("paper.yaml").data.clip_length;
  ImportanceNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  const ClipBatch batch = maps_batch(c, 2, 5, t, {5, 3});
  const ModelOutput out = net->forward(batch);
  ASSERT_EQ(out.scores.sizes(), (std::vector<int64_t>{2, 5}));
  ASSERT_EQ(out.logits.sizes(), (std::vector<int64_t>{2, 5, 2}));
  EXPECT_TRUE(torch::isfinite(out.scores).all().item<bool>());
  EXPECT_EQ(out.scores[1].narrow(0, 3, 2).abs().sum().item<float>(), 0.0f);  // padding scores 0
  const ModelInfo info = describe_model(c, t, 5);
  EXPECT_GT(info.params_total, 0);
  EXPECT_GT(info.flops_per_clip, 0);
  int64_t counted = 0;
  for (const auto& p : net->parameters()) counted += p.numel();
  EXPECT_EQ(info.params_total, counted);
}

TEST_P(PaperSize, ImageFreeRunsOnBoxesAndEgoAlone) {
  if (GetParam() == "yolo") GTEST_SKIP() << "yolo is image-free already";
  const ModelConfig c = with_kind(test::tiny_config(), GetParam(), /*image_free=*/true);
  ImportanceNet net(c);
  const ClipBatch batch = test::random_batch(c, 2, 4, 3, {4, 2}, /*images=*/false);
  const ModelOutput out = net->forward(batch);
  EXPECT_EQ(out.scores.sizes(), (std::vector<int64_t>{2, 4}));
  EXPECT_TRUE(torch::isfinite(out.scores).all().item<bool>());
}

// 16 constructed clips (3 objects each) labelled by the box's position: each head fits them
// (cross-entropy of the two-way logits, plus Li's auxiliary loss).
TEST_P(PaperSize, OverfitsSixteenConstructedClips) {
  at::set_num_threads(2);
  torch::manual_seed(1);
  const ModelConfig c = with_kind(test::tiny_config(), GetParam());
  const int64_t t = test::tiny_clip_length();
  ImportanceNet net(c);
  // Backbone maps given (frozen mode): the heads learn, the test stays fast on 2 shared cores.
  ClipBatch batch = maps_batch(c, 16, 3, t, std::vector<int64_t>(16, 3));
  // label: the box's centre lies left of the middle (a function of the box every kind sees)
  torch::Tensor last = batch.boxes.select(2, t - 1);
  torch::Tensor labels = ((last.select(2, 0) + last.select(2, 2)) < c.input_size).to(torch::kFloat);  // [16, 3]
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(3e-3));
  net->train();
  double first = 0, last_ce = 0;
  for (int step = 0; step < 300; ++step) {
    const ModelOutput out = net->forward(batch);
    torch::Tensor ce = torch::nn::functional::cross_entropy(out.logits.flatten(0, 1), labels.flatten().to(torch::kLong));
    torch::Tensor loss = out.aux_loss.defined() ? ce + out.aux_loss : ce;
    if (step == 0) first = ce.item<double>();
    last_ce = ce.item<double>();
    if (last_ce < 0.05) break;
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
  }
  // Scored in the mode it was trained in (BatchNorm on batch statistics), as tests/train/overfit_test.
  torch::NoGradGuard no_grad;
  const torch::Tensor scores = net->forward(batch).scores;
  const double accuracy = ((scores > 0.5).to(torch::kFloat) == labels).to(torch::kFloat).mean().item<double>();
  EXPECT_GE(accuracy, 0.95) << GetParam() << ": cross-entropy " << first << " -> " << last_ce;
}

INSTANTIATE_TEST_SUITE_P(Table2, PaperSize, ::testing::ValuesIn(kKinds),
                         [](const auto& info) { return info.param; });

TEST(Baselines, LiHasAnAuxiliaryLossOnlyInTrainingWithTargets) {
  const ModelConfig c = with_kind(test::tiny_config(), "li");
  ImportanceNet net(c);
  ClipBatch batch = maps_batch(c, 2, 3, 3, {3, 1});
  batch.frame_maps = batch.flow_maps = batch.semantic_maps = torch::Tensor();
  batch.frames = torch::rand({2, 3, 3, c.input_size, c.input_size});
  net->train();
  EXPECT_TRUE(net->forward(batch).aux_loss.defined());
  net->eval();
  EXPECT_FALSE(net->forward(batch).aux_loss.defined());
  net->train();
  batch.future_yaw_rate = torch::Tensor();
  EXPECT_FALSE(net->forward(batch).aux_loss.defined());
}

TEST(Baselines, ZhangAndLiAndOhnBarBuildNoFlowBackbone) {
  for (const char* kind : {"zhang", "li", "ohnbar_visual"}) {
    ImportanceNet net(with_kind(test::tiny_config(), kind));
    EXPECT_FALSE(net->backbone(BackboneKind::kFlow)) << kind;
    EXPECT_TRUE(net->backbone(BackboneKind::kFrame)) << kind;
    EXPECT_FALSE(net->backbone(BackboneKind::kSemantic)) << kind;
  }
  ImportanceNet goal(with_kind(test::tiny_config(), "goal"));
  EXPECT_TRUE(goal->backbone(BackboneKind::kFlow));
  ImportanceNet yolo(with_kind(test::tiny_config(), "yolo"));
  EXPECT_FALSE(yolo->backbone(BackboneKind::kFrame));
}

}  // namespace
}  // namespace toi::model
