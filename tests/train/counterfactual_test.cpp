// Counterfactual supervision of the guidance factors (src/train/counterfactual.h): the targets of
// each factor's pass from the rule side files, the loss by hand (and that it never trains the
// full pass), bad input, and a training run that uses it on a real toi synth set.
#include "train/counterfactual.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/error.h"
#include "core/fs.h"
#include "test_util.h"
#include "train/trainer.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

using model::Guidance;

// Runs `fn`, expects a toi::Error naming `file` (line 0) whose message contains `needle`.
void expect_counterfactual_error(const std::function<void()>& fn, const std::string& file, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "expected toi::Error containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), file) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// DIR/annotations/toi/0001.txt with 3 objects at frame 4 and its side file; drive 0002 of a
// training-only source without one.
std::vector<data::Drive> drives_with_rules(const std::string& dir, bool with_rules = true) {
  make_dirs(dir + "/annotations/toi");
  make_dirs(dir + "/annotations/rules");
  data::Drive d;
  d.id = "0001";
  d.annotation_file = dir + "/annotations/toi/0001.txt";
  if (with_rules)
    atomic_write(dir + "/annotations/rules/0001.txt",
                 data::format_rule_labels({{4, 1, 1, "intention", false, 0, 1, 1},
                                           {4, 2, 1, "semantic_context", false, 1, 1, 0},
                                           {4, 3, 0, "traffic_rule", true, 1, 1, 1}}));
  data::Drive other;
  other.id = "ob_S1";
  other.source = "ob";
  other.annotation_file = dir + "/elsewhere/S1.txt";
  return {d, other};
}

// Clip 0: drive 0001's three objects, then a padded slot; clip 1: one object of drive ob_S1.
run::TrainBatch batch_of_two() {
  run::TrainBatch b;
  b.labels = torch::tensor({{1.f, 1.f, 0.f, 0.f}, {1.f, 0.f, 0.f, 0.f}});
  b.weights = torch::tensor({{1.f, 1.f, 1.f, 0.f}, {2.f, 0.f, 0.f, 0.f}});
  b.inputs.valid = torch::tensor({{true, true, true, false}, {true, false, false, false}});
  b.objects = {{{"0001", 4, 1, 1}, {"0001", 4, 2, 1}, {"0001", 4, 3, 0}}, {{"ob_S1", 7, 9, 1}}};
  return b;
}

TEST(Counterfactual, TargetsOfEachFactorFromTheSideFiles) {
  test::TempDir dir;
  const CounterfactualTargets targets(drives_with_rules(dir.str()));
  EXPECT_EQ(targets.drives(), 1u);
  const run::TrainBatch b = batch_of_two();
  const auto straight = targets.of(b, Guidance::kIntention);
  EXPECT_TRUE(straight.labels.equal(torch::tensor({{0.f, 1.f, 0.f, 0.f}, {0.f, 0.f, 0.f, 0.f}})));
  EXPECT_TRUE(straight.changed.equal(torch::tensor({{1.f, 0.f, 0.f, 0.f}, {0.f, 0.f, 0.f, 0.f}})));
  EXPECT_TRUE(straight.supervised.equal(torch::tensor({{1.f, 1.f, 1.f, 0.f}, {0.f, 0.f, 0.f, 0.f}})));
  const auto sidewalk = targets.of(b, Guidance::kSemantics);
  EXPECT_TRUE(sidewalk.changed.equal(torch::tensor({{0.f, 1.f, 0.f, 0.f}, {0.f, 0.f, 0.f, 0.f}})));
  // Object 3 is a traffic-rule case flipped by noise to 0: its world's label (0) equals the label.
  const auto solid = targets.of(b, Guidance::kTrafficRule);
  EXPECT_TRUE(solid.labels.equal(torch::tensor({{1.f, 1.f, 0.f, 0.f}, {0.f, 0.f, 0.f, 0.f}})));
  EXPECT_EQ(solid.changed.sum().item<float>(), 0.f);
}

TEST(Counterfactual, LossByHandAndTheFullPassIsNotTrainedByIt) {
  test::TempDir dir;
  const CounterfactualTargets targets(drives_with_rules(dir.str()));
  const run::TrainBatch b = batch_of_two();
  torch::manual_seed(1);
  model::ModelOutput full, off;
  full.logits = torch::randn({2, 4, 2}).requires_grad_(true);
  off.logits = torch::randn({2, 4, 2}).requires_grad_(true);
  const torch::Tensor loss = counterfactual_loss(full, {off}, {Guidance::kIntention}, b, targets, 3.0, 0);
  // By hand: object 1 towards 0 (its world's label), objects 2 and 3 towards the full pass's own
  // score; 4 valid objects in the batch (the unsupervised one counts in the mean, as padding not).
  const auto p_full = torch::softmax(full.logits.detach(), -1).select(-1, 1);
  const auto logp = torch::log_softmax(off.logits.detach(), -1);
  auto bce = [&](int64_t i, int64_t j, double y) {
    return -(y * logp[i][j][1].item<double>() + (1 - y) * logp[i][j][0].item<double>());
  };
  const double expected = 3.0 * (bce(0, 0, 0.0) + bce(0, 1, p_full[0][1].item<double>()) +
                                 bce(0, 2, p_full[0][2].item<double>())) / 4.0;
  EXPECT_NEAR(loss.item<double>(), expected, 1e-5);
  loss.backward();
  EXPECT_FALSE(full.logits.grad().defined() && full.logits.grad().abs().sum().item<double>() > 0);
  EXPECT_GT(off.logits.grad().abs().sum().item<double>(), 0);
  EXPECT_EQ(off.logits.grad()[1].abs().sum().item<double>(), 0) << "the source without side files is not supervised";
}

TEST(Counterfactual, BadInputIsAClearError) {
  test::TempDir dir;
  expect_counterfactual_error([&] { CounterfactualTargets t(drives_with_rules(dir.str(), false)); },
                              dir / "annotations/rules", "needs the rule side files");
  const CounterfactualTargets targets(drives_with_rules(dir.str()));
  run::TrainBatch b = batch_of_two();
  b.objects[0][2].obj_id = 8;
  expect_counterfactual_error([&] { targets.of(b, Guidance::kIntention); }, dir / "annotations/rules/0001.txt",
                              "no row for frame 4, object 8");
}

// A real set toi synth made (its side files beside the annotations): the weight adds the
// factors' passes to the loss, and a model without guidance refuses it.
TEST(Counterfactual, TrainsOnASynthSet) {
  at::set_num_threads(2);
  test::TempDir dir;
  ExperimentConfig config = test::tiny_image_config();
  config.train.epochs = 1;
  config.train.backbone_mode = "frozen";
  config.eval.pr_curve = false;
  const DataSources sources = test::prepared_synth_set(dir.str(), config);
  TrainHooks hooks;
  hooks.progress = false;
  double loss[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    ExperimentConfig c = config;
    c.train.counterfactual_weight = k == 0 ? 0.0 : 5.0;
    TrainRequest r;
    r.sources = sources;
    r.run_dir = dir / ("run" + std::to_string(k));
    const TrainResult result = run_training(c, r, hooks);
    ASSERT_EQ(result.history.size(), 1u);
    loss[k] = result.history[0].train_loss;
    EXPECT_TRUE(std::isfinite(loss[k]));
    if (k == 0) {
      EXPECT_NEAR(loss[k], result.history[0].train_bce + result.history[0].train_focal, 1e-4);
    }
  }
  EXPECT_GT(loss[1], loss[0]) << "the factors' passes add their loss";
  ExperimentConfig plain = test::tiny_image_free_config();
  plain.model.use_trg = false;
  plain.train.counterfactual_weight = 1.0;
  TrainRequest r;
  r.sources = sources;
  r.run_dir = dir / "plain";
  expect_counterfactual_error([&] { run_training(plain, r, hooks); }, "", "no guidance factor");
}

}  // namespace
}  // namespace toi::train
