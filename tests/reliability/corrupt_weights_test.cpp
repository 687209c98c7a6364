// Truncated and bit-flipped LibTorch files (issue 8): a toi checkpoint, a torch.save `.pth`
// state dict (one written here and torchvision's real ones in ../shared/data), a TorchScript
// segmentation model. Every variant is a toi::Error naming the file or, for a byte the format
// ignores, exactly the good file's weights / output (corrupt_util.h). PyTorch's own zip reader
// skips the CRC-32 checks; toi verifies every entry first (core/zip.h), which is what makes a
// flip inside a tensor an error instead of a silently different weight. Also: a checkpoint of
// another config lists every mismatched key with both shapes.
#include <gtest/gtest.h>

#include <torch/script.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "config/experiment.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "corrupt_util.h"
#include "infer/run.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "prep/semantic.h"
#include "prep/tiny_segmenter.h"
#include "prep/torchscript_segmenter.h"
#include "test_util.h"
#include "train/train_fixtures.h"

namespace toi {
namespace {

model::StateDict state_of(const torch::nn::Module& m) {
  model::StateDict out;
  for (const auto& p : m.named_parameters(true)) out[p.key()] = p.value();
  for (const auto& b : m.named_buffers(true)) out[b.key()] = b.value();
  return out;
}

bool same_state(const model::StateDict& a, const model::StateDict& b) {
  if (a.size() != b.size()) return false;
  for (const auto& [k, v] : a) {
    auto it = b.find(k);
    if (it == b.end() || it->second.scalar_type() != v.scalar_type() || !torch::equal(it->second, v)) return false;
  }
  return true;
}

// ---- checkpoints ---------------------------------------------------------------------------

// The fuzz seed of the checkpoint container (fuzz/seeds/checkpoint/tiny.ckpt) is a real
// checkpoint of a Linear(3, 2): it must stay one. TOI_WRITE_FUZZ_SEEDS=1 rewrites it.
TEST(CheckpointSeeds, CommittedSeedIsALoadableCheckpoint) {
  const std::string seed = std::string(TOI_SOURCE_DIR) + "/fuzz/seeds/checkpoint/tiny.ckpt";
  const std::string state("\x01\x02state", 7);
  if (const char* w = std::getenv("TOI_WRITE_FUZZ_SEEDS"); w && std::string(w) == "1") {
    torch::manual_seed(1);
    torch::nn::Linear linear(3, 2);
    model::save_checkpoint(seed, *linear, "model:\n  hidden: 2\n", state);
  }
  torch::nn::Linear loaded(3, 2);
  const auto contents = model::load_checkpoint(seed, *loaded);
  EXPECT_EQ(contents.version, model::kCheckpointVersion);
  EXPECT_EQ(contents.config_yaml, "model:\n  hidden: 2\n");
  EXPECT_EQ(contents.training_state, state);
  EXPECT_LT(read_file(seed).size(), 4096u) << "fuzz.sh runs with -max_len=4096";
}

TEST(CorruptWeights, CheckpointTruncatedOrBitFlippedIsAnErrorNamingItOrTheSameWeights) {
  test::TempDir dir;
  const model::ModelConfig config = test::tiny_image_free_config().model;
  torch::manual_seed(4);
  model::ImportanceNet net(config);
  model::save_checkpoint(dir / "good.pt", *net, "name: tiny\n", "training state");
  const std::string good = read_file(dir / "good.pt");
  const model::StateDict reference = state_of(*net);
  const auto counts = test::sweep(dir / "checkpoint.pt", good, [&](const std::string& p) {
    model::ImportanceNet fresh(config);
    const auto contents = model::load_checkpoint(p, *fresh);
    return same_state(state_of(*fresh), reference) && contents.config_yaml == "name: tiny\n" &&
           contents.training_state == "training state";
  }, /*truncation_must_fail=*/true, /*flip_must_fail=*/false, /*stride=*/509);
  EXPECT_GT(counts.variants, 200);
  EXPECT_GT(counts.errors, counts.variants * 3 / 4);
}

// The error says which entry is corrupt.
TEST(CorruptWeights, CheckpointWithAFlippedWeightNamesTheFileAndTheEntry) {
  test::TempDir dir;
  const model::ModelConfig config = test::tiny_image_free_config().model;
  model::ImportanceNet net(config);
  model::save_checkpoint(dir / "checkpoint.pt", *net, "name: tiny\n");
  std::string bytes = read_file(dir / "checkpoint.pt");
  bytes[bytes.size() / 2] ^= 0x04;  // inside model.pth's tensor data
  atomic_write(dir / "checkpoint.pt", bytes);
  model::ImportanceNet fresh(config);
  try {
    model::load_checkpoint(dir / "checkpoint.pt", *fresh);
    FAIL() << "a flipped weight loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), dir / "checkpoint.pt");
    EXPECT_NE(std::string(e.what()).find("CRC-32 mismatch in entry 'archive/model.pth'"), std::string::npos) << e.what();
  }
}

// A run trained with one config, loaded (as `toi predict` / `toi eval` do) with another whose
// shapes differ: the error names the checkpoint and lists every missing, unexpected and
// mis-shaped key, each with the file's and the model's shape.
TEST(CheckpointOfAnotherConfig, ListsEveryMismatchedKeyWithBothShapes) {
  test::TempDir dir;
  ExperimentConfig config = test::tiny_image_free_config();
  model::ImportanceNet trained(config.model);
  make_dirs(dir / "run");
  atomic_write(dir / "run/config.yaml", to_yaml(config));
  model::save_checkpoint(dir / "run/checkpoint.pt", *trained, to_yaml(config));
  ExperimentConfig other = config;
  other.model.hidden = 16;
  other.model.use_trg = !config.model.use_trg;
  const model::StateDict file = state_of(*trained);
  const model::StateDict wanted = state_of(*model::ImportanceNet(other.model));
  std::string message;
  try {
    infer::load_model(dir / "run", config, {"model.hidden=16", std::string("model.use_trg=") + (other.model.use_trg ? "true" : "false")});
  } catch (const Error& e) {
    message = e.what();
  }
  ASSERT_FALSE(message.empty()) << "a checkpoint of another config loaded";
  EXPECT_EQ(message.find(dir / "run/checkpoint.pt"), 0u) << message;
  int mismatched = 0;
  for (const auto& [k, v] : wanted) {
    auto it = file.find(k);
    if (it == file.end()) {
      ++mismatched;
      EXPECT_NE(message.find(k + " ["), std::string::npos) << "missing key not listed: " << k << "\n" << message;
    } else if (it->second.sizes() != v.sizes()) {
      ++mismatched;
      EXPECT_NE(message.find(k + ": file ["), std::string::npos) << "mis-shaped key not listed: " << k << "\n" << message;
    }
  }
  for (const auto& [k, v] : file)
    if (!wanted.count(k)) {
      ++mismatched;
      EXPECT_NE(message.find(k + " ["), std::string::npos) << "unexpected key not listed: " << k << "\n" << message;
    }
  EXPECT_GT(mismatched, 3);
  EXPECT_NE(message.find("wrong shapes"), std::string::npos) << message;
}

// ---- torch.save state dicts (.pth) ----------------------------------------------------------

TEST(CorruptWeights, PthTruncatedOrBitFlippedIsAnErrorNamingItOrTheSameTensors) {
  test::TempDir dir;
  torch::manual_seed(5);
  const model::StateDict state{{"conv1.weight", torch::randn({8, 3, 3, 3})},
                               {"bn1.running_mean", torch::randn({8})},
                               {"bn1.num_batches_tracked", torch::tensor(int64_t{7})},
                               {"fc.weight", torch::randn({10, 32})}};
  model::write_state_dict_file(dir / "good.pth", state);
  const auto counts = test::sweep(dir / "resnet18.pth", read_file(dir / "good.pth"), [&](const std::string& p) {
    return same_state(model::read_state_dict_file(p), state);
  }, true, false, 211);
  EXPECT_GT(counts.errors, counts.variants * 3 / 4);
}

// torchvision's files as PyTorch 1.13 wrote them: the zip format like the one above; the legacy
// (pre-1.6) format has no checksum at all, so a flip inside a tensor cannot be detected there:
// truncations are errors, and no flip may crash or throw anything but a toi::Error.
TEST(RealDataCorruptWeights, TorchvisionPthZipTruncatedOrBitFlippedIsAnErrorOrTheSameTensors) {
  TOI_REQUIRE_SHARED_DATA();
  test::TempDir dir;
  const std::string real = test::shared_data_dir() + "/torch/resnet18_w8_torchvision_names.pth";
  const model::StateDict reference = model::read_state_dict_file(real);
  const auto counts = test::sweep(dir / "resnet18.pth", read_file(real), [&](const std::string& p) {
    return same_state(model::read_state_dict_file(p), reference);
  }, true, false, 16411);
  EXPECT_GT(counts.errors, counts.variants * 3 / 4);
}

TEST(RealDataCorruptWeights, TorchvisionPthLegacyTruncatedIsAnErrorAndFlipsNeverCrash) {
  TOI_REQUIRE_SHARED_DATA();
  test::TempDir dir;
  const std::string real = test::shared_data_dir() + "/torch/resnet18_w8_torchvision_names_legacy.pth";
  const std::string good = read_file(real);
  const model::StateDict reference = model::read_state_dict_file(real);
  const std::string path = dir / "legacy.pth";
  test::SweepCounts counts;
  for (size_t n : test::truncation_lengths(good.size()))
    test::expect_error_or_identical(path, "truncated to " + std::to_string(n), good.substr(0, n),
                                    [&](const std::string& p) { return same_state(model::read_state_dict_file(p), reference); },
                                    counts, true);
  int silent = 0;
  for (size_t p : test::flip_positions(good.size(), 16411)) {
    std::string bad = good;
    bad[p] ^= 0x08;
    std::remove(path.c_str());
    std::ofstream(path, std::ios::binary).write(bad.data(), std::streamsize(bad.size()));
    try {
      if (!same_state(model::read_state_dict_file(path), reference)) ++silent;  // no checksum in the format
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "byte " << p << ": exception other than toi::Error: " << e.what();
    }
  }
  RecordProperty("legacy_silent_flips", silent);
}

// ---- TorchScript ------------------------------------------------------------------------------


TEST(CorruptWeights, TorchScriptTruncatedOrBitFlippedIsAnErrorNamingItOrTheSameOutput) {
  test::TempDir dir;
  torch::jit::Module m("TinySegmenter");
  m.register_parameter("scale", torch::ones({16}), false);  // a tensor inside the file as well
  m.define(test::kTinySegmenter);
  m.save(dir / "good.pt");
  cv::Mat frame(6, 8, CV_8UC3);
  for (int x = 0; x < 8; ++x) frame.col(x).setTo(cv::Scalar(30 * x, 40, 50));
  const cv::Mat reference = prep::make_torchscript_segmenter(dir / "good.pt", 1)->segment(frame);
  const auto counts = test::sweep(dir / "segmenter.pt", read_file(dir / "good.pt"), [&](const std::string& p) {
    const cv::Mat labels = prep::make_torchscript_segmenter(p, 1)->segment(frame);
    return labels.size() == reference.size() && cv::norm(labels, reference, cv::NORM_INF) == 0;
  }, true, false, 67);
  EXPECT_GT(counts.errors, counts.variants * 3 / 4);
}

}  // namespace
}  // namespace toi
