// The trainer in-process on the image-free tiny model: run folder contents, determinism,
// schedule, NaN stop keeping the last good checkpoint, and `toi eval`'s outputs.
#include "train/trainer.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <csignal>
#include <limits>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "test_util.h"
#include "train/evaluate_run.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

TrainRequest request_for(const test::TempDir& tmp, const std::string& run) {
  TrainRequest r;
  r.sources.annotations_dir = tmp / "ann";
  r.run_dir = tmp / run;
  return r;
}

TrainHooks quiet() {
  TrainHooks h;
  h.progress = false;
  h.handle_signals = false;
  return h;
}

double max_abs_diff(const std::string& ckpt_a, const std::string& ckpt_b,
                    const model::ModelConfig& config) {
  model::ImportanceNet a(config), b(config);
  model::load_checkpoint(ckpt_a, *a);
  model::load_checkpoint(ckpt_b, *b);
  double worst = 0;
  auto pa = a->named_parameters(), pb = b->named_parameters();
  for (const auto& p : pa)
    worst = std::max(worst, (p.value() - pb[p.key()]).abs().max().item<double>());
  return worst;
}

TEST(Schedule, CosineFromLrToZero) {
  TrainConfig c;
  c.lr = 1e-4;
  EXPECT_DOUBLE_EQ(learning_rate(c, 0, 100), 1e-4);
  EXPECT_NEAR(learning_rate(c, 50, 100), 0.5e-4, 1e-15);
  EXPECT_NEAR(learning_rate(c, 25, 100), 0.5e-4 * (1 + std::cos(M_PI / 4)), 1e-15);
  EXPECT_NEAR(learning_rate(c, 100, 100), 0.0, 1e-15);
  c.schedule = "constant";
  EXPECT_DOUBLE_EQ(learning_rate(c, 70, 100), 1e-4);
}

TEST(Trainer, WritesRunFolderAndIsDeterministic) {
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 2, 10);
  const ExperimentConfig config = test::tiny_image_free_config();
  const auto a = run_training(config, request_for(tmp, "a"), quiet());
  ASSERT_EQ(a.history.size(), 3u);
  EXPECT_FALSE(a.interrupted);
  EXPECT_EQ(a.steps, 15);  // 10 training clips of drive 0001, batch 2, 3 epochs
  for (const char* f : {"config.yaml", "split.txt", "checkpoint.pt", "metrics.jsonl"})
    EXPECT_TRUE(file_exists(tmp / ("a/" + std::string(f)))) << f;
  const std::string metrics_text = read_file(tmp / "a/metrics.jsonl");
  const auto lines = split_lines(metrics_text);
  ASSERT_EQ(lines.size(), 3u);
  const auto j = nlohmann::json::parse(std::string(lines[2].text));
  EXPECT_EQ(j["epoch"], 3);
  EXPECT_EQ(j["test_objects"], 30);  // drive 0002: 10 clips x 3 objects
  EXPECT_TRUE(j.contains("test_ap") && j.contains("test_f1") && j.contains("test_acc"));
  EXPECT_TRUE(std::isfinite(a.history[2].train_loss));
  // The split file names drive 0002 as test.
  EXPECT_NE(read_file(tmp / "a/split.txt").find("test 0002 0"), std::string::npos);
  // Same config, same data, same threads: identical weights and metrics.
  const auto b = run_training(config, request_for(tmp, "b"), quiet());
  EXPECT_EQ(max_abs_diff(tmp / "a/checkpoint.pt", tmp / "b/checkpoint.pt", config.model), 0.0);
  EXPECT_EQ(a.history[2].train_loss, b.history[2].train_loss);
  EXPECT_EQ(a.history[2].test.ap, b.history[2].test.ap);
  // A second run into the same folder without --resume is refused.
  EXPECT_THROW(run_training(config, request_for(tmp, "a"), quiet()), Error);
}

// train.init_from: a fresh run starts from another run's weights (its first epoch's loss then far
// below a fresh start's); another architecture, a folder without a checkpoint and a box-level
// baseline are refused.
TEST(Trainer, InitFromStartsAtTheRunsWeights) {
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 2, 10);
  ExperimentConfig config = test::tiny_image_free_config();
  config.train.optimizer = "adamw";  // learns the toy rule within a few epochs
  config.train.epochs = 6;
  const auto pre = run_training(config, request_for(tmp, "pre"), quiet());
  config.train.epochs = 1;
  const auto fresh = run_training(config, request_for(tmp, "fresh"), quiet());
  config.train.init_from = tmp / "pre";
  const auto tuned = run_training(config, request_for(tmp, "tuned"), quiet());
  EXPECT_LT(tuned.history[0].train_loss, 0.8 * fresh.history[0].train_loss);

  config.model.hidden = 16;
  try {
    run_training(config, request_for(tmp, "other"), quiet());
    FAIL() << "expected another architecture to be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("train.init_from"), std::string::npos) << e.what();
  }
  config = test::tiny_image_free_config();
  config.train.init_from = tmp / "nowhere";
  EXPECT_THROW(run_training(config, request_for(tmp, "none"), quiet()), Error);
  config.model.kind = "logreg";
  config.train.init_from = tmp / "pre";
  EXPECT_THROW(run_training(config, request_for(tmp, "logreg"), quiet()), Error);
}

TEST(Trainer, ResumeRefusesAnotherConfig) {
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 2, 6);
  ExperimentConfig config = test::tiny_image_free_config();
  config.train.epochs = 1;
  run_training(config, request_for(tmp, "r"), quiet());
  auto again = request_for(tmp, "r");
  again.resume = true;
  config.train.lr = 0.5;
  try {
    run_training(config, again, quiet());
    FAIL() << "resumed with another lr";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lr"), std::string::npos) << e.what();
  }
}

// For each optimiser (the paper's SGD, AdamW of configs/boxes.yaml: its moments are part of the
// checkpointed state).
class ResumeWithOptimizer : public ::testing::TestWithParam<const char*> {};

TEST_P(ResumeWithOptimizer, ResumeInProcessMatchesUninterrupted) {
  // Stops at a signal-like flag after step 7 (mid epoch 2) via the hook, then resumes.
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 2, 10);
  ExperimentConfig config = test::tiny_image_free_config();
  config.train.optimizer = GetParam();
  if (config.train.optimizer == "adamw") config.train.lr = 1e-3;
  const auto full = run_training(config, request_for(tmp, "full"), quiet());
  // Interrupt with a real SIGTERM raised by the hook: the handler sets the flag, the loop
  // checkpoints after this step and returns.
  TrainHooks hooks = quiet();
  hooks.handle_signals = true;
  hooks.after_step = [](int64_t step, model::ImportanceNet&) {
    if (step == 7) std::raise(SIGTERM);
  };
  const auto part = run_training(config, request_for(tmp, "part"), hooks);
  ASSERT_TRUE(part.interrupted);
  EXPECT_EQ(part.signal, SIGTERM);
  EXPECT_EQ(part.steps, 7);
  EXPECT_EQ(part.history.size(), 1u);
  auto resume = request_for(tmp, "part");
  resume.resume = true;
  const auto rest = run_training(config, resume, quiet());
  EXPECT_EQ(rest.steps, 15);
  ASSERT_EQ(rest.history.size(), 3u);
  EXPECT_LE(max_abs_diff(tmp / "full/checkpoint.pt", tmp / "part/checkpoint.pt", config.model),
            1e-6);
  for (size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(rest.history[e].train_loss, full.history[e].train_loss) << "epoch " << e + 1;
    EXPECT_EQ(rest.history[e].test.ap, full.history[e].test.ap) << "epoch " << e + 1;
    EXPECT_EQ(rest.history[e].test.f1, full.history[e].test.f1) << "epoch " << e + 1;
  }
}
INSTANTIATE_TEST_SUITE_P(Trainer, ResumeWithOptimizer, ::testing::Values("sgd", "adamw"),
                         [](const auto& info) { return std::string(info.param); });

TEST(Trainer, NanLossStopsAndKeepsLastGoodCheckpoint) {
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 2, 10);
  const ExperimentConfig config = test::tiny_image_free_config();
  // Checkpoints at global steps 2, 4, 5 (epoch end), 6: after step 7 a weight is poisoned, as
  // a diverging update would, so step 8's loss is NaN.
  std::string good;
  TrainHooks hooks = quiet();
  hooks.after_step = [&](int64_t step, model::ImportanceNet& net) {
    if (step != 7) return;
    good = read_file(tmp / "n/checkpoint.pt");
    torch::NoGradGuard no_grad;
    net->parameters()[0].view(-1)[0] = std::numeric_limits<float>::quiet_NaN();
  };
  try {
    run_training(config, request_for(tmp, "n"), hooks);
    FAIL() << "a run with NaN weights finished";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("loss is NaN at epoch 2 step 3"), std::string::npos) << what;
    EXPECT_NE(what.find("last good checkpoint"), std::string::npos) << what;
  }
  // The checkpoint of step 6 is untouched, loads, and is finite.
  EXPECT_EQ(read_file(tmp / "n/checkpoint.pt"), good);
  model::ImportanceNet net(config.model);
  model::load_checkpoint(tmp / "n/checkpoint.pt", *net);
  for (const auto& p : net->parameters()) EXPECT_TRUE(torch::isfinite(p).all().item<bool>());
  // metrics.jsonl still holds the one finished epoch.
  EXPECT_EQ(split_lines(read_file(tmp / "n/metrics.jsonl")).size(), 1u);
}

TEST(Trainer, DivergingLearningRateStopsWithAMessage) {
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 2, 10);
  ExperimentConfig config = test::tiny_image_free_config();
  config.train.lr = 1e30;
  config.train.schedule = "constant";
  try {
    run_training(config, request_for(tmp, "d"), quiet());
    FAIL() << "a diverging run finished";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("NaN") != std::string::npos || what.find("Inf") != std::string::npos)
        << what;
  }
}

TEST(Evaluate, WritesReportCurveScoresAndJson) {
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 2, 10);
  const ExperimentConfig config = test::tiny_image_free_config();
  run_training(config, request_for(tmp, "e"), quiet());
  EvalRequest request;
  request.run_dir = tmp / "e";
  request.sources.annotations_dir = tmp / "ann";
  request.progress = false;
  const auto result = evaluate_run(run_config(tmp / "e", {}), request);
  EXPECT_EQ(result.evaluation.overall.objects, 30);
  ASSERT_EQ(result.drives, (std::vector<std::string>{"0002"}));
  for (const char* f : {"report.md", "pr_curve.png", "scores.csv", "metrics.json"})
    EXPECT_TRUE(file_exists(tmp / ("e/eval/" + std::string(f)))) << f;
  const auto j = nlohmann::json::parse(read_file(tmp / "e/eval/metrics.json"));
  for (const char* k : {"ap", "f1", "acc", "objects"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["objects"], 30);
  // The scores agree with the trainer's last test evaluation.
  const std::string metrics_text = read_file(tmp / "e/metrics.jsonl");
  const auto lines = split_lines(metrics_text);
  const auto last = nlohmann::json::parse(std::string(lines.back().text));
  if (!last["test_ap"].is_null()) {
    EXPECT_NEAR(j["ap"].get<double>(), last["test_ap"].get<double>(), 1e-9);
  }
  // All annotated frames of both drives.
  request.split = "all";
  const auto all = evaluate_run(run_config(tmp / "e", {}), request);
  EXPECT_EQ(all.evaluation.overall.objects, 60);
  EXPECT_EQ(all.evaluation.per_drive.size(), 2u);
  EXPECT_TRUE(file_exists(tmp / "e/eval-all/report.md"));
}

}  // namespace
}  // namespace toi::train
