// The importance network: sizes, every switch combination, masking, invariances, the stages.
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <ATen/autocast_mode.h>

#include <filesystem>
#include <set>
#include <tuple>

#include "model/backbone.h"
#include "model/guidance.h"
#include "model/importance_net.h"
#include "model/lstm.h"
#include "model/model_info.h"
#include "model_test_util.h"

namespace toi::model {
namespace {

using test::random_batch;
using test::tiny_config;

int64_t count(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

TEST(ModelSize, PaperConfigHas176Point6MillionParameters) {
  torch::NoGradGuard no_grad;
  ModelConfig c = test::config_file("paper.yaml").model;
  ImportanceNet net(c);
  const double total = static_cast<double>(count(*net));
  EXPECT_NEAR(total, 176.6e6, 0.005 * 176.6e6) << total;
  std::map<std::string, int64_t> by_module;
  for (const auto& [name, n] : net->parameters_by_module()) by_module[name] = n;
  // Parts named by the issue: 3 x 11.18 M ResNet18, 2 x 53.2 M LSTM, 26.2 M OIE linear.
  EXPECT_EQ(by_module["frame_backbone"], 11176512);
  EXPECT_EQ(by_module["semantic_backbone"], 11176512);
  const int64_t lstm = 4 * 256 * (51200 + 256) + 2 * 4 * 256 + 4 * 256 * (256 + 256) + 2 * 4 * 256;
  EXPECT_NEAR(lstm, 53.2e6, 0.05e6);
  int64_t frame_lstm = 0;
  for (const auto& p : net->named_parameters())
    if (p.key().rfind("ofe.frame_lstm.", 0) == 0) frame_lstm += p.value().numel();
  EXPECT_EQ(frame_lstm, lstm);
  EXPECT_GT(by_module["ofe"], 2 * lstm);
  EXPECT_GT(by_module["oie"], 102400 * 256);
}

TEST(ModelSize, ModelInfoAgreesWithTheModel) {
  ModelConfig c = tiny_config();
  ModelInfo info = describe_model(c, 4, 5);
  EXPECT_EQ(info.params_total, count(*ImportanceNet(c)));
  EXPECT_GT(info.flops_per_clip, 0);
  // Paper-size backbone: ResNet18 at 224 is 1.82 G multiply-adds.
  EXPECT_NEAR(resnet18_macs(64, 224), 1.814e9, 0.01e9);
}

// The bench's split of the heads by what bounds them counts what flops_per_clip counts, for the
// paper model folded and not, without DISG, image-free and for a Table 2 network.
TEST(ModelSize, HeadsPartsSumToTheHeadsFlops) {
  std::vector<ModelConfig> configs(6);
  configs[1].fold_heads = false;
  configs[2].use_disg = false;
  configs[3].image_free = true;
  configs[4].kind = "zhang";
  configs[5].use_trg = false;
  configs[5].use_geometry = true;
  for (const ModelConfig& c : configs) {
    double want = 0, got = 0, read_weights = 0;
    for (const auto& [part, f] : flops_per_clip(c, 16, 10, /*inference=*/true))
      if (part != "backbones" && part != "lstm_projection") want += f;
    for (const HeadsPart& p : heads_parts(c, 16, 10)) {
      got += p.flops;
      if (p.kind == "read") read_weights = p.weights;
    }
    EXPECT_NEAR(got, want, 1e-9 * want) << c.kind << " fold " << c.fold_heads << " disg " << c.use_disg;
    if (c.kind == "importance_net" && !c.image_free) {  // the OIE's Linear over [a_d, a_s] (folded) or f_ois
      EXPECT_DOUBLE_EQ(read_weights, (c.fold_heads && c.use_disg ? 2.0 : 1.0) * 1024 * 100 * 256);
    }
  }
}

TEST(Backbone, EvalFoldsBatchNormIntoTheConvolutionsAndFollowsChanges) {
  torch::manual_seed(21);
  ResNet18Backbone bb(8);
  // Non-trivial BatchNorm statistics and affine parameters.
  {
    torch::NoGradGuard no_grad;
    for (auto& m : bb->modules(false))
      if (auto* bn = m->as<torch::nn::BatchNorm2d>()) {
        bn->running_mean.uniform_(-0.5, 0.5);
        bn->running_var.uniform_(0.5, 2.0);
        bn->weight.uniform_(0.5, 1.5);
        bn->bias.uniform_(-0.2, 0.2);
      }
  }
  bb->eval();
  const torch::Tensor x = torch::rand({2, 3, 64, 64}).contiguous(at::MemoryFormat::ChannelsLast);
  const torch::Tensor unfolded = bb->forward(x).detach();  // grad mode on: the modules themselves
  EXPECT_EQ(bb->folds(), 0);
  torch::NoGradGuard no_grad;
  torch::Tensor folded = bb->forward(x);
  EXPECT_EQ(bb->folds(), 20);  // stem + 8 blocks x 2 + 3 downsamples
  EXPECT_LE((folded - unfolded).abs().max().item<double>(), 1e-4 * (1.0 + unfolded.abs().max().item<double>()));
  bb->forward(x);
  EXPECT_EQ(bb->folds(), 20);  // cached
  // Changing one BatchNorm (as load_state_dict or an optimiser step would) refolds that conv.
  for (auto& m : bb->modules(false))
    if (auto* bn = m->as<torch::nn::BatchNorm2d>()) {
      bn->running_var.mul_(4.0);
      break;
    }
  folded = bb->forward(x);
  EXPECT_EQ(bb->folds(), 21);
  torch::GradMode::set_enabled(true);
  const torch::Tensor changed = bb->forward(x).detach();
  torch::GradMode::set_enabled(false);
  EXPECT_GT((changed - unfolded).abs().max().item<double>(), 1e-3);
  EXPECT_LE((folded - changed).abs().max().item<double>(), 1e-4 * (1.0 + changed.abs().max().item<double>()));
  // Training mode never folds: batch statistics.
  bb->train();
  bb->forward(x);
  EXPECT_EQ(bb->folds(), 21);
}

// ---- every combination of the 8 switches --------------------------------------------------
using Switches = std::tuple<bool, bool, bool, bool, bool, bool, bool, bool>;

ModelConfig with_switches(const Switches& s) {
  ModelConfig c = tiny_config();
  std::tie(c.use_spatial, c.use_temporal, c.use_disg, c.use_semantics, c.use_intention, c.use_trg,
           c.use_interaction, c.use_weighting) = s;
  return c;
}

// The parameter-name prefixes a combination must create (true) or must not (false).
std::map<std::string, bool> expected_parts(const ModelConfig& c) {
  const bool disg = c.use_spatial && c.use_disg;
  return {{"frame_backbone.", c.use_spatial || c.use_temporal},
          {"flow_backbone.", c.use_spatial || c.use_temporal},
          {"semantic_backbone.", disg && c.use_semantics},
          {"ofe.spatial_attention.", c.use_spatial},
          {"ofe.frame_lstm.", c.use_temporal},
          {"ofe.temporal_attention.", c.use_temporal},
          {"disg.", disg},
          {"trg.lane_linear.", c.use_trg && c.use_interaction},
          {"trg.attention.", c.use_trg && c.use_interaction},
          {"trg.gate.", c.use_trg && c.use_weighting},
          {"oie.spatial_linear.", c.use_spatial},
          {"geometry.", !c.use_spatial && !c.use_temporal},
          {"oie.mlp_out.", true}};
}

class SwitchCombination : public ::testing::TestWithParam<Switches> {};

TEST_P(SwitchCombination, ShapesMaskingAndGradients) {
  torch::manual_seed(1);
  ModelConfig c = with_switches(GetParam());
  ImportanceNet net(c);
  net->train();
  const int64_t t = test::tiny_clip_length();
  ClipBatch batch = random_batch(c, 2, 4, t, {4, 2});
  ModelOutput out = net->forward(batch);
  ASSERT_EQ(out.scores.sizes(), (std::vector<int64_t>{2, 4}));
  EXPECT_TRUE(out.scores.isfinite().all().item<bool>());
  EXPECT_GE(out.scores.min().item<float>(), 0.0f);
  EXPECT_LE(out.scores.max().item<float>(), 1.0f);
  EXPECT_EQ(out.scores[1][2].item<float>(), 0.0f);
  EXPECT_EQ(out.scores[1][3].item<float>(), 0.0f);
  EXPECT_EQ(out.gate_p.defined(), c.use_trg && c.use_weighting);

  // A loss over the valid objects: every created parameter must receive a non-zero gradient.
  torch::Tensor target = torch::rand({2, 4});
  (out.scores - target).pow(2).sum().backward();
  std::set<std::string> created;
  for (const auto& p : net->named_parameters()) {
    created.insert(p.key());
    ASSERT_TRUE(p.value().grad().defined()) << p.key() << " has no gradient";
    EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key() << " has a zero gradient";
  }
  // ... and what the combination does not use is not created.
  for (const auto& [prefix, wanted] : expected_parts(c)) {
    bool found = false;
    for (const auto& name : created) found |= name.rfind(prefix, 0) == 0;
    EXPECT_EQ(found, wanted) << prefix;
  }

  // Padded objects are masked out: changing their inputs changes nothing.
  net->eval();
  torch::NoGradGuard no_grad;
  ModelOutput a = net->forward(batch);
  ClipBatch changed = batch;
  changed.boxes = batch.boxes.clone();
  changed.boxes[1].narrow(0, 2, 2).mul_(0.5).add_(3.0);
  ModelOutput b = net->forward(changed);
  EXPECT_TRUE(torch::allclose(a.scores, b.scores, 1e-6, 1e-6)) << a.scores << b.scores;
}

INSTANTIATE_TEST_SUITE_P(AllSwitches, SwitchCombination,
                         ::testing::Combine(::testing::Bool(), ::testing::Bool(), ::testing::Bool(),
                                            ::testing::Bool(), ::testing::Bool(), ::testing::Bool(),
                                            ::testing::Bool(), ::testing::Bool()));

// ---- gate modes, geometry and image-free --------------------------------------------------
std::map<std::string, bool> gate_has_grad(const std::string& mode) {
  torch::manual_seed(2);
  ModelConfig c = tiny_config();
  c.gate = mode;
  ImportanceNet net(c);
  ClipBatch batch = random_batch(c, 2, 3, test::tiny_clip_length(), {3, 2});
  net->forward(batch).scores.sum().backward();
  std::map<std::string, bool> out;
  for (const auto& p : net->named_parameters())
    if (p.key().rfind("trg.gate.", 0) == 0)
      out[p.key()] = p.value().grad().defined() && p.value().grad().abs().sum().item<double>() > 0;
  return out;
}

TEST(Gate, SteAndSoftTrainTheGateHardDoesNot) {
  for (const auto& [k, has] : gate_has_grad("ste")) EXPECT_TRUE(has) << k;
  for (const auto& [k, has] : gate_has_grad("soft")) EXPECT_TRUE(has) << k;
  for (const auto& [k, has] : gate_has_grad("hard")) EXPECT_FALSE(has) << k;
}

TEST(Gate, CoefficientPerMode) {
  torch::Tensor p = torch::tensor({0.2f, 0.49f, 0.5f, 0.9f}, torch::requires_grad());
  const double alpha = 0.001;
  for (const std::string mode : {"hard", "ste"}) {
    torch::Tensor pc = gate_coefficient(p, alpha, mode);
    EXPECT_TRUE(torch::allclose(pc, torch::tensor({1.0f, 1.0f, 0.001f, 0.001f}))) << mode << pc;
  }
  torch::Tensor soft = gate_coefficient(p, alpha, "soft");
  EXPECT_TRUE(torch::allclose(soft, 1.0 - p * (1.0 - alpha)));
  gate_coefficient(p, alpha, "ste").sum().backward();  // straight-through: d p_c / d p = -(1 - alpha)
  EXPECT_TRUE(torch::allclose(p.grad(), torch::full({4}, -(1.0 - alpha))));
}

TEST(Gate, ClosedGateScalesTheFeatureByAlpha) {
  ModelConfig c = tiny_config();
  c.use_interaction = false;  // f^m = base: the gate's effect is visible directly
  c.alpha = 0.01;
  TrafficRuleGuidance trg(c);
  torch::Tensor base = torch::randn({1, 3, c.hidden});
  torch::Tensor valid = torch::ones({1, 3}, torch::kBool);
  torch::Tensor lanes = torch::zeros({1, 3, 2 * c.lanes * c.lane_points});
  auto gate_bias = [&](double v) {
    torch::NoGradGuard no_grad;
    for (auto& p : trg->named_parameters()) {
      if (p.key() == "gate.weight") p.value().zero_();
      if (p.key() == "gate.bias") p.value().fill_(v);
    }
  };
  gate_bias(3.0);  // p = sigmoid(3) >= 0.5: closed
  TrafficRuleOutput closed = trg->forward(base, lanes, valid);
  EXPECT_TRUE((closed.p >= 0.5).all().item<bool>());
  EXPECT_TRUE(torch::allclose(closed.f_ol, base * 0.01, 1e-6, 1e-7));
  gate_bias(-3.0);  // p < 0.5: open, p_c = 1
  TrafficRuleOutput open = trg->forward(base, lanes, valid);
  EXPECT_TRUE(torch::allclose(open.f_ol, base));
}

TEST(Intention, MaskSelectionAtBetaPlusMinusEpsilon) {
  const double beta = 2.2, eps = 1e-3;
  torch::Tensor e = torch::tensor({beta + eps, beta - eps, 0.0, -beta + eps, -beta - eps}, torch::kDouble);
  torch::Tensor cls = intention_class(e, beta);
  EXPECT_TRUE(torch::equal(cls, torch::tensor({1, 0, 0, 0, -1}, torch::kLong))) << cls;
  torch::Tensor m = intention_mask(cls, 10, 10, 1.0, 1.5);  // [5, 10, 10]
  auto row = [](std::vector<float> v) { return torch::tensor(v); };
  const torch::Tensor left = row({1, 1, 1, 1, 1, 1.5, 1.5, 1.5, 1.5, 1.5});    // m_l: right half b
  const torch::Tensor straight = row({1, 1, 1, 1.5, 1.5, 1.5, 1.5, 1, 1, 1});  // m_s: middle 4 columns
  const torch::Tensor right = row({1.5, 1.5, 1.5, 1.5, 1.5, 1, 1, 1, 1, 1});   // m_r: left half b
  for (int64_t r = 0; r < 10; ++r) {
    EXPECT_TRUE(torch::equal(m[0][r], left));
    EXPECT_TRUE(torch::equal(m[1][r], straight));
    EXPECT_TRUE(torch::equal(m[3][r], straight));
    EXPECT_TRUE(torch::equal(m[4][r], right));
  }
}

TEST(Intention, DisgOutputFollowsTheSelectedMask) {
  torch::manual_seed(3);
  ModelConfig c = tiny_config();
  DriverIntentionSemanticsGuidance disg(c, 16);
  torch::NoGradGuard no_grad;
  torch::Tensor f_os = torch::randn({1, 16, 32}), scene = torch::rand({1, 16, 10, 10});
  torch::Tensor idx = torch::zeros({1}, torch::kLong);
  auto run = [&](double e) { return disg->forward(f_os, scene, torch::tensor({e}), idx); };
  const double eps = 1e-3;
  EXPECT_TRUE(torch::equal(run(c.beta - eps), run(0.0)));   // both straight
  EXPECT_FALSE(torch::allclose(run(c.beta + eps), run(c.beta - eps)));  // left vs straight
  EXPECT_TRUE(torch::equal(run(-c.beta + eps), run(0.0)));
  EXPECT_FALSE(torch::allclose(run(-c.beta - eps), run(0.0)));  // right vs straight
}


// DISG projects each clip's scene once and shares it among the clip's objects: the result and
// the gradients must be those of LibTorch's MultiheadAttention on the per-object copies.
TEST(Intention, DisgSharedSceneEqualsTorchAttentionPerObject) {
  torch::manual_seed(4);
  ModelConfig c = tiny_config();
  c.use_intention = false;  // the attention alone: scene projection, then MHCA
  DriverIntentionSemanticsGuidance disg(c, 16);
  auto* project = disg->named_children()["project"]->as<torch::nn::Conv2d>();
  auto attention = disg->named_children()["attention"]->as<torch::nn::MultiheadAttention>();
  ASSERT_NE(project, nullptr);
  ASSERT_NE(attention, nullptr);
  torch::Tensor f_os = torch::randn({5, 9, 32}), scene = torch::rand({3, 16, 4, 5});  // V=5, B=3
  torch::Tensor clip_index = torch::tensor({0, 0, 1, 2, 2}, torch::kLong);
  torch::Tensor got = disg->forward(f_os, scene, torch::zeros({3}), clip_index);
  torch::Tensor kv = project->forward(scene).flatten(2).permute({2, 0, 1}).index_select(1, clip_index);
  torch::Tensor q = f_os.transpose(0, 1);
  torch::Tensor want = std::get<0>(attention->forward(q, kv, kv, {}, false)).transpose(0, 1) + f_os;
  EXPECT_TRUE(torch::allclose(got, want, 1e-5, 1e-6)) << (got - want).abs().max().item<float>();

  got.sum().backward();
  torch::Tensor grad_got = attention->in_proj_weight.grad().clone();
  disg->zero_grad();
  want.sum().backward();
  torch::Tensor grad_want = attention->in_proj_weight.grad();
  EXPECT_TRUE(torch::allclose(grad_got, grad_want, 1e-4, 1e-5));
}
// ---- invariances and the staged API --------------------------------------------------------
TEST(Invariance, PermutingObjectsPermutesScores) {
  torch::manual_seed(4);
  ModelConfig c = tiny_config();
  c.use_geometry = true;
  ImportanceNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  ClipBatch batch = random_batch(c, 2, 5, test::tiny_clip_length(), {5, 3});
  torch::Tensor perm = torch::tensor({3, 0, 4, 1, 2}, torch::kLong);
  ClipBatch permuted = batch;
  permuted.boxes = batch.boxes.index_select(1, perm);
  permuted.valid = batch.valid.index_select(1, perm);
  ModelOutput a = net->forward(batch), b = net->forward(permuted);
  EXPECT_TRUE(torch::allclose(a.scores.index_select(1, perm), b.scores, 1e-5, 1e-6));
}

TEST(Stages, ForwardEqualsHeadsOfStagedPieces) {
  torch::manual_seed(5);
  ModelConfig c = tiny_config();
  ImportanceNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  const int64_t t = test::tiny_clip_length(), n = 3;
  ClipBatch batch = random_batch(c, 2, n, t, {3, 2});
  ModelOutput reference = net->forward(batch);

  // As a streaming estimator would: one frame and one object at a time.
  HeadInputs in;
  const int64_t ch = 8 * c.backbone_width, r = c.roi_size, h4 = 4 * c.hidden;
  in.frame_roi_mean = torch::zeros({2, n, ch, r, r});
  in.flow_roi_mean = torch::zeros({2, n, ch, r, r});
  in.frame_projection = torch::zeros({2, n, t, h4});
  in.flow_projection = torch::zeros({2, n, t, h4});
  for (int64_t b = 0; b < 2; ++b) {
    for (int64_t f = 0; f < t; ++f) {
      torch::Tensor vm = net->backbone_maps(BackboneKind::kFrame, batch.frames[b][f].unsqueeze(0));
      torch::Tensor mm = net->backbone_maps(BackboneKind::kFlow, batch.flows[b][f].unsqueeze(0));
      for (int64_t o = 0; o < n; ++o) {
        if (!batch.valid[b][o].item<bool>()) continue;
        torch::Tensor box = batch.boxes[b][o][f].unsqueeze(0);
        torch::Tensor rv = net->roi_features(vm, box), rm = net->roi_features(mm, box);
        in.frame_roi_mean[b][o] += rv[0] / static_cast<double>(t);
        in.flow_roi_mean[b][o] += rm[0] / static_cast<double>(t);
        in.frame_projection[b][o][f] = net->lstm_input_projection(Stream::kFrame, rv.flatten(1))[0];
        in.flow_projection[b][o][f] = net->lstm_input_projection(Stream::kFlow, rm.flatten(1))[0];
      }
    }
  }
  in.semantic_maps = net->backbone_maps(BackboneKind::kSemantic, batch.semantic);
  in.boxes = batch.boxes;
  in.valid = batch.valid;
  in.lanes = batch.lanes;
  in.lane_valid = batch.lane_valid;
  in.yaw_rate = batch.yaw_rate;
  ModelOutput staged = net->heads(in);
  EXPECT_TRUE(torch::allclose(staged.scores, reference.scores, 1e-5, 1e-5))
      << (staged.scores - reference.scores).abs().max().item<float>();
  EXPECT_TRUE(torch::allclose(staged.logits, reference.logits, 1e-5, 1e-5));

  // Frozen mode: the same maps given instead of the images.
  ClipBatch frozen = batch;
  frozen.frames = frozen.flows = frozen.semantic = torch::Tensor();
  const int64_t cells = c.input_size / 32;
  frozen.frame_maps = net->backbone_maps(BackboneKind::kFrame, batch.frames.flatten(0, 1)).view({2, t, ch, cells, cells});
  frozen.flow_maps = net->backbone_maps(BackboneKind::kFlow, batch.flows.flatten(0, 1)).view({2, t, ch, cells, cells});
  frozen.semantic_maps = in.semantic_maps;
  EXPECT_TRUE(torch::allclose(net->forward(frozen).scores, reference.scores, 1e-5, 1e-5));
}

TEST(Stages, Bf16PrecisionStaysClose) {
  torch::manual_seed(6);
  ModelConfig c = tiny_config();
  ImportanceNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  ClipBatch batch = random_batch(c, 1, 2, test::tiny_clip_length(), {2});
  ModelOutput fp32 = net->forward(batch);
  ModelConfig bf = c;
  bf.precision = "bf16";
  ImportanceNet net16(bf);
  net16->eval();
  // Same weights.
  auto src = net->named_parameters(), dst = net16->named_parameters();
  for (auto& p : dst) p.value().copy_(src[p.key()]);
  auto sb = net->named_buffers(), db = net16->named_buffers();
  for (auto& b : db) b.value().copy_(sb[b.key()]);
  ModelOutput half = net16->forward(batch);
  EXPECT_EQ(half.scores.scalar_type(), torch::kFloat);
  EXPECT_LT((half.scores - fp32.scores).abs().max().item<float>(), 0.05f);
  EXPECT_FALSE(at::autocast::is_cpu_enabled());  // the scope is restored
}

// The bf16 copy used for deployment: same keys, bf16 values equal to the rounded fp32 ones, and
// its heads under bf16 autocast (LayerNorm and masked attention in fp32) stay near fp32 scores
// for every switch that adds a LayerNorm or a masked attention.
TEST(Stages, Bf16CopyHeadsStayClose) {
  for (const bool image_free : {false, true}) {
    torch::manual_seed(7);
    ModelConfig c = tiny_config();
    c.image_free = image_free;
    c.use_geometry = true;
    ImportanceNet net(c);
    net->eval();
    torch::NoGradGuard no_grad;
    ClipBatch batch = random_batch(c, 2, 3, test::tiny_clip_length(), {3, 1});
    const HeadInputs in = net->prepare(batch);
    const ModelOutput fp32 = net->heads(in);
    ImportanceNet copy = converted_copy(net, torch::kBFloat16);
    const auto src = net->named_parameters();
    for (const auto& p : copy->named_parameters()) {
      ASSERT_EQ(p.value().scalar_type(), torch::kBFloat16) << p.key();
      ASSERT_TRUE(p.value().equal(src[p.key()].to(torch::kBFloat16))) << p.key();
    }
    ModelOutput half;
    {
      PrecisionScope scope("bf16");
      half = copy->heads(in);
    }
    const torch::Tensor diff = (half.scores.to(torch::kFloat) - fp32.scores).abs();
    EXPECT_LT(diff.max().item<float>(), 0.05f) << "image_free " << image_free;
    EXPECT_EQ(half.scores.to(torch::kFloat)[1][1].item<float>(), 0.f) << "padding stays masked";
  }
}

TEST(ImageFree, RunsWithoutFramesForAnyClipLength) {
  ModelConfig c = test::config_file("image_free/net.yaml").model;
  ImportanceNet net(c);
  EXPECT_FALSE(net->backbone(BackboneKind::kFrame));
  for (int64_t t : {4, 7, 16}) {
    ClipBatch batch = random_batch(c, 2, 3, t, {3, 1}, /*images=*/false);
    ModelOutput out = net->forward(batch);
    ASSERT_EQ(out.scores.sizes(), (std::vector<int64_t>{2, 3}));
    EXPECT_EQ(out.scores[1][2].item<float>(), 0.0f);
  }
}

TEST(BoxFeatures, QuantileAndZscoreNormalisationFitTheTrainingObjects) {
  ModelConfig c = test::config_file("image_free/net.yaml").model;
  c.box_features = 3;
  torch::manual_seed(0);
  torch::Tensor x = torch::randn({1000, 3}) * torch::tensor({1.0, 5.0, 0.1}) + torch::tensor({0.0, 2.0, -1.0});
  x.select(1, 2).copy_((x.select(1, 2) > -1.0).to(torch::kFloat));  // a binary feature
  c.box_norm = "quantile";
  BoxFeatureEncoder q(c);
  q->fit(x);
  torch::Tensor u = q->normalise(x);
  EXPECT_GE(u.min().item<float>(), -1.0f);
  EXPECT_LE(u.max().item<float>(), 1.0f);
  // A continuous feature's quantiles come out uniform: its median maps to ~0, its extremes to +-1.
  EXPECT_NEAR(u.select(1, 0).median().item<float>(), 0.0f, 0.02f);
  EXPECT_NEAR(u.select(1, 1).min().item<float>(), -1.0f, 1e-6f);
  EXPECT_NEAR(u.select(1, 1).max().item<float>(), 1.0f, 1e-6f);
  // Monotone: the order of a feature is kept.
  torch::Tensor order_x = x.select(1, 1).argsort(), order_u = u.select(1, 1).argsort();
  EXPECT_TRUE(torch::equal(x.select(1, 1).index_select(0, order_u).diff() >= 0,
                           torch::ones({999}, torch::kBool)));
  EXPECT_EQ(order_x.size(0), 1000);
  c.box_norm = "zscore";
  BoxFeatureEncoder z(c);
  z->fit(x);
  torch::Tensor v = z->normalise(x);
  EXPECT_LT(v.mean(0).abs().max().item<float>(), 1e-4f);
  EXPECT_NEAR(v.std(0)[1].item<float>(), 1.0f, 1e-3f);
  // The statistics are buffers: a copy through a state dict scores the same.
  EXPECT_EQ(z->named_buffers().size(), 4u);
}

TEST(BoxFeatures, ImageFreeNetWithHandFeaturesTrainsTheirEncoder) {
  ModelConfig c = test::config_file("image_free/net.yaml").model;
  c.box_features = 5;
  ImportanceNet net(c);
  ASSERT_TRUE(net->has_box_features());
  ClipBatch batch = random_batch(c, 2, 3, 6, {3, 1}, /*images=*/false);
  net->fit_box_statistics(batch.box_features.flatten(0, 1));
  ModelOutput out = net->forward(batch);
  ASSERT_EQ(out.scores.sizes(), (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(out.scores[1][2].item<float>(), 0.0f);
  out.scores.sum().backward();
  bool encoder_grad = false;
  for (const auto& p : net->named_parameters())
    if (p.key().rfind("box_features.", 0) == 0 && p.value().grad().defined())
      encoder_grad = encoder_grad || p.value().grad().abs().sum().item<float>() > 0;
  EXPECT_TRUE(encoder_grad);
  ClipBatch missing = batch;
  missing.box_features = torch::Tensor();
  EXPECT_ANY_THROW(net->forward(missing));
}

TEST(BoxFeatures, EnsembleScoresAreTheMeanOfItsMembersProbabilities) {
  ModelConfig c = test::config_file("image_free/net.yaml").model;
  c.box_features = 4;
  c.use_geometry = false;
  c.use_trg = false;
  c.box_ensemble = 3;
  ImportanceNet net(c);
  net->eval();
  ClipBatch batch = random_batch(c, 2, 3, 5, {3, 2}, /*images=*/false);
  ModelOutput out = net->forward(batch);
  ASSERT_EQ(out.member_logits.sizes(), (std::vector<int64_t>{3, 2, 3, 2}));
  torch::Tensor mean = torch::softmax(out.member_logits, 3).mean(0).select(2, 1);
  EXPECT_LT((out.scores[0] - mean[0]).abs().max().item<float>(), 1e-6f);
  EXPECT_EQ(out.scores[1][2].item<float>(), 0.0f);
  // Members differ (independent initialisation).
  EXPECT_GT((out.member_logits[0] - out.member_logits[1]).abs().max().item<float>(), 1e-4f);
  ModelConfig bad = c;
  bad.use_trg = true;
  EXPECT_ANY_THROW(ImportanceNet{bad});
}

TEST(Lstm, MatchesTorchLstmWithTheSameWeights) {
  torch::manual_seed(7);
  Lstm ours(12, 8, 2);
  torch::nn::LSTM ref(torch::nn::LSTMOptions(12, 8).num_layers(2).batch_first(true));
  {
    torch::NoGradGuard no_grad;
    auto mine = ours->named_parameters();
    for (auto& p : ref->named_parameters()) p.value().copy_(mine[p.key()]);
  }
  torch::Tensor x = torch::randn({3, 5, 12});
  torch::Tensor expected = std::get<0>(ref->forward(x)).select(1, 4);
  EXPECT_TRUE(torch::allclose(ours->forward(x), expected, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(ours->forward_projected(ours->input_projection(x)), expected, 1e-5, 1e-6));
}

}  // namespace
}  // namespace toi::model

namespace toi::model {
namespace {

// Every ablation file of the paper's Tables 3-7 loads, keeps the paper's sizes and runs at tiny
// sizes with its switches.
TEST(AblationConfigs, EveryRowLoadsAndRuns) {
  const ModelConfig paper = test::config_file("paper.yaml").model;
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(TOI_SOURCE_DIR) + "/configs/ablation")) {
    ExperimentConfig e = load_config(entry.path().string());
    ++files;
    EXPECT_EQ(e.model.input_size, paper.input_size) << entry.path();
    EXPECT_EQ(e.model.backbone_width, paper.backbone_width) << entry.path();
    EXPECT_EQ(e.data.clip_length, 16) << entry.path();
    ModelConfig c = tiny_config();
    c.use_spatial = e.model.use_spatial;
    c.use_temporal = e.model.use_temporal;
    c.use_disg = e.model.use_disg;
    c.use_semantics = e.model.use_semantics;
    c.use_intention = e.model.use_intention;
    c.use_trg = e.model.use_trg;
    c.use_interaction = e.model.use_interaction;
    c.use_weighting = e.model.use_weighting;
    c.mask_a = e.model.mask_a;
    c.mask_b = e.model.mask_b;
    c.alpha = e.model.alpha;
    if (e.model.kind == "saliency") continue;  // training-free, no network (tests/prep/saliency_test.cpp)
    c.kind = e.model.kind;                     // Table 2: the baselines (tests/model/baselines_test.cpp)
    c.box_features = e.model.box_features;
    ImportanceNet net(c);
    torch::NoGradGuard no_grad;
    ModelOutput out = net->forward(random_batch(c, 1, 2, test::tiny_clip_length(), {2}));
    EXPECT_TRUE(out.scores.isfinite().all().item<bool>()) << entry.path();
  }
  EXPECT_EQ(files, 8 + 4 + 4 + 3 + 3 + 7);
  EXPECT_FALSE(load_config(std::string(TOI_SOURCE_DIR) + "/configs/ablation/table3_row1.yaml").model.use_trg);
  EXPECT_EQ(load_config(std::string(TOI_SOURCE_DIR) + "/configs/ablation/table7_row1.yaml").model.mask_b, 2.5);
}

}  // namespace
}  // namespace toi::model

namespace toi::model {
namespace {

// model/folded_spatial.h: at inference the spatial path's output projections are folded into
// DISG's query and the OIE linear; scores stay those of the unfolded path (grad recorded).
TEST(FoldedSpatialPath, EqualsTheUnfoldedHeadsAndRefoldsWhenWeightsChange) {
  for (bool disg : {true, false}) {
    ModelConfig config = test::tiny_config();
    config.use_disg = disg;
    torch::manual_seed(11);
    ImportanceNet net(config);
    net->eval();
    const ClipBatch batch = test::random_batch(config, 2, 4, test::tiny_clip_length(), {3, 2});
    const HeadInputs in = [&] {
      torch::NoGradGuard no_grad;
      return net->prepare(batch);
    }();
    const torch::Tensor unfolded = net->heads(in).scores.detach();  // grad mode on: the unfolded path
    EXPECT_FALSE(net->folds_spatial());
    torch::NoGradGuard no_grad;
    ASSERT_TRUE(net->folds_spatial());
    const torch::Tensor folded = net->heads(in).scores;
    EXPECT_LT((folded - unfolded).abs().max().item<double>(), 1e-5) << "disg " << disg;
    EXPECT_FALSE(torch::equal(folded, torch::zeros_like(folded)));
    // A weight change (as an optimiser step makes) refolds: still equal.
    for (auto& p : net->named_parameters())
      if (p.key().find("spatial_attention.out_proj.weight") != std::string::npos) p.value().add_(torch::randn_like(p.value()) * 0.2);
    const torch::Tensor folded2 = net->heads(in).scores;
    torch::Tensor unfolded2;
    {
      torch::AutoGradMode grad(true);
      unfolded2 = net->heads(in).scores.detach();
    }
    EXPECT_FALSE(torch::allclose(folded2, folded));
    EXPECT_LT((folded2 - unfolded2).abs().max().item<double>(), 1e-5) << "disg " << disg;
  }
}

}  // namespace
}  // namespace toi::model
