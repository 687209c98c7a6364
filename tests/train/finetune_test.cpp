// Fine-tuned training (train.backbone_mode finetune, the paper's own mode and the default) at the
// configs' own settings: 2 LibTorch threads, channels-last backbones, backbone_batch 8, so that
// a clip's frames leave remainder batches (of 3 at T = 11). The tiny and testbed configs through
// the real pipeline (toi synth -> toi prepare -> run_training), and one optimiser step at paper
// width and size. These shapes reached oneDNN's faulty 1x1 backward-weights kernel (tests/model/
// onednn_fault_test.cpp) and aborted with heap corruption on AVX-512 CPUs before the workaround.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/process.h"
#include "model/importance_net.h"
#include "model/model_test_util.h"
#include "test_util.h"
#include "train/loss.h"
#include "train/run_data.h"
#include "train/trainer.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

// The process as `toi` runs it: its main keeps freed memory in the heap (core/process.h), which
// decides where an overrun lands; with glibc's defaults the same overrun went unnoticed here.
class FineTune : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ASSERT_TRUE(keep_freed_memory()); }
};

// The config file as a user runs it, for one epoch, fine-tuned (its default).
ExperimentConfig finetune_config(const std::string& file, int clip_length) {
  ExperimentConfig c = test::config_file(file);
  c.train.backbone_mode = "finetune";
  c.train.feature_cache = "memory";
  c.train.epochs = 1;
  c.data.clip_length = clip_length;
  return c;
}

// The data of the report: `toi synth --drives 3 --frames 40 --seed 5`, prepared at the config's
// size, split as the config says (tiny: the paper's frame split, 99 training clips: 12 steps of
// 8 clips and one of 3, whose semantic maps went through the backbone as a batch of 3).
void train_one_epoch(const ExperimentConfig& config, const test::TempDir& dir, int drives = 3, int frames = 40) {
  ASSERT_EQ(config.train.threads, 2) << "the default: the fault needs 2 threads";
  ASSERT_EQ(config.model.backbone_batch, 8) << "the default";
  ASSERT_TRUE(config.model.channels_last) << "the default";
  const DataSources sources = test::prepared_synth_set(dir.str(), config, drives, frames, /*seed=*/5);
  const size_t clips = load_run_data(config, sources).train_clips.size();
  const size_t last_batch = clips % static_cast<size_t>(config.train.batch_size);
  ASSERT_EQ(last_batch % 2, 1u) << clips << " training clips: the last step must have an odd number of clips";
  TrainRequest request;
  request.sources = sources;
  request.run_dir = dir / "run";
  TrainHooks hooks;
  hooks.progress = false;
  hooks.handle_signals = false;
  const TrainResult result = run_training(config, request, hooks);
  ASSERT_EQ(result.history.size(), 1u);
  EXPECT_EQ(result.steps, static_cast<int64_t>((clips + config.train.batch_size - 1) / config.train.batch_size));
  EXPECT_TRUE(std::isfinite(result.history[0].train_loss));
}

TEST_F(FineTune, TinyConfigTrainsAtItsDefaults) {
  test::TempDir dir;
  train_one_epoch(finetune_config("tiny.yaml", test::tiny_clip_length()), dir);
}

// T = 11: besides the odd last step, each clip's 11 frames go through a backbone as a batch of 8
// and a remainder.
TEST_F(FineTune, TinyConfigTrainsWithARemainderBatch) {
  test::TempDir dir;
  train_one_epoch(finetune_config("tiny.yaml", 11), dir);
}

TEST_F(FineTune, TestbedConfigTrainsWithARemainderBatch) {
  test::TempDir dir;
  ExperimentConfig c = finetune_config("testbed.yaml", 11);
  // Its by-drive split on 4 drives of 41 frames, drive 0004 tested: 123 training clips, a last
  // step of 3 (its own test drives are those of a 16-drive set).
  c.data.test_drives = {"0004"};
  train_one_epoch(c, dir, 4, 41);
}

// configs/paper.yaml as it is (320 px, full-width ResNet18s, 176.6 M parameters), one clip of
// 11 frames with 3 objects: one forward, loss, backward and SGD step.
TEST_F(FineTune, OneStepAtPaperWidth) {
  at::set_num_threads(2);
  torch::manual_seed(1);
  const ExperimentConfig c = test::config_file("paper.yaml");
  ASSERT_EQ(c.model.backbone_width, 64);
  model::ImportanceNet net(c.model);
  net->train();
  torch::optim::SGD sgd(net->parameters(), torch::optim::SGDOptions(c.train.lr).momentum(c.train.momentum));
  const model::ClipBatch batch = test::random_batch(c.model, 1, 3, 11, {3});
  const model::ModelOutput out = net->forward(batch);
  const torch::Tensor labels = torch::tensor({{1, 0, 0}});
  const LossTerms loss = importance_loss(out.logits, labels, batch.valid, c.train.focal_gamma, c.train.focal_alpha);
  sgd.zero_grad();
  loss.total.backward();
  sgd.step();
  EXPECT_TRUE(std::isfinite(loss.total.item<double>()));
  int with_grad = 0;
  for (const auto& p : net->named_parameters())
    if (p.key().find("backbone") != std::string::npos && p.value().grad().defined()) ++with_grad;
  EXPECT_GT(with_grad, 0) << "the backbones were fine-tuned";
}

}  // namespace
}  // namespace toi::train
