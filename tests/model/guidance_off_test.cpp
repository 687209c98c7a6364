// A guidance factor switched off at inference (heads(inputs, Guidance), the reasons of
// run/explain.h) is the ablation switch of the config on the same weights: intention off =
// use_intention=false, traffic rule off = use_trg=false; semantics off reads an all-zero scene.
#include <gtest/gtest.h>

#include "model/importance_net.h"
#include "model_test_util.h"

namespace toi::model {
namespace {

// `to` takes every parameter and buffer of `from` that it has (by name).
void copy_shared(const ImportanceNet& from, ImportanceNet& to) {
  torch::NoGradGuard no_grad;
  const auto source_params = from->named_parameters();
  const auto source_buffers = from->named_buffers();
  for (auto& p : to->named_parameters()) p.value().copy_(source_params[p.key()]);
  for (auto& b : to->named_buffers()) b.value().copy_(source_buffers[b.key()]);
}

class GuidanceOff : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = test::tiny_config();
    torch::manual_seed(4);
    net_ = ImportanceNet(config_);
    net_->eval();
    batch_ = test::random_batch(config_, 3, 4, test::tiny_clip_length(), {4, 2, 3});
    batch_.yaw_rate = torch::tensor({6.0f, -7.0f, 5.0f});  // left, right, left: masks that differ from 1
  }
  // The net with one config switch off, holding net_'s weights (of the parts it has), in eval mode.
  ImportanceNet ablated_copy(bool ModelConfig::*use) {
    ModelConfig without = config_;
    without.*use = false;
    ImportanceNet ablated(without);
    copy_shared(net_, ablated);
    ablated->eval();
    return ablated;
  }
  torch::Tensor scores_of(ImportanceNet& net, Guidance off = Guidance::kNone) {
    torch::NoGradGuard no_grad;
    return net->heads(net->prepare(batch_), off).scores;
  }
  ModelConfig config_;
  ImportanceNet net_{nullptr};
  ClipBatch batch_;
};

TEST_F(GuidanceOff, TheFactorsOfTheConfig) {
  EXPECT_EQ(net_->guidance_factors(),
            (std::vector<Guidance>{Guidance::kIntention, Guidance::kSemantics, Guidance::kTrafficRule}));
  ModelConfig no_trg = config_;
  no_trg.use_trg = false;
  EXPECT_EQ(ImportanceNet(no_trg)->guidance_factors(), (std::vector<Guidance>{Guidance::kIntention, Guidance::kSemantics}));
  EXPECT_STREQ(guidance_name(Guidance::kTrafficRule), "traffic_rule");
}

TEST_F(GuidanceOff, IntentionOffIsUseIntentionFalse) {
  ImportanceNet ablated = ablated_copy(&ModelConfig::use_intention);
  const torch::Tensor off = scores_of(net_, Guidance::kIntention);
  EXPECT_TRUE(torch::allclose(off, scores_of(ablated), 1e-6, 1e-6));
  EXPECT_GT((off - scores_of(net_)).abs().max().item<float>(), 1e-6);  // the mask mattered
  EXPECT_TRUE(torch::allclose(scores_of(net_), scores_of(net_, Guidance::kNone)));  // and is restored
}

TEST_F(GuidanceOff, TrafficRuleOffIsUseTrgFalse) {
  ImportanceNet ablated = ablated_copy(&ModelConfig::use_trg);
  EXPECT_TRUE(torch::allclose(scores_of(net_, Guidance::kTrafficRule), scores_of(ablated), 1e-6, 1e-6));
}

TEST_F(GuidanceOff, SemanticsOffReadsAnEmptyScene) {
  torch::NoGradGuard no_grad;
  HeadInputs in = net_->prepare(batch_);
  const torch::Tensor off = net_->heads(in, Guidance::kSemantics).scores;
  in.semantic_maps = torch::zeros_like(in.semantic_maps);
  EXPECT_TRUE(torch::allclose(off, net_->heads(in).scores));
}

// heads_without shares the passes' common parts and gives each pass's scores, with and without
// the temporal path (without it TRG refines the spatial embedding, so it is recomputed too).
TEST_F(GuidanceOff, SharedPassesEqualSeparateOnes) {
  for (bool temporal : {true, false}) {
    ModelConfig c = config_;
    c.use_temporal = temporal;
    torch::manual_seed(6);
    ImportanceNet net(c);
    net->eval();
    torch::NoGradGuard no_grad;
    const HeadInputs in = net->prepare(batch_);
    const auto factors = net->guidance_factors();
    const auto shared = net->heads_without(in, factors);
    ASSERT_EQ(shared.size(), factors.size());
    for (size_t k = 0; k < factors.size(); ++k)
      EXPECT_TRUE(torch::allclose(shared[k].scores, net->heads(in, factors[k]).scores, 1e-6, 1e-7))
          << guidance_name(factors[k]) << (temporal ? "" : " (no temporal path)");
  }
}

}  // namespace
}  // namespace toi::model
