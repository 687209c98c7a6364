// Weights I/O: torch.save-format state dicts (written here and by PyTorch), checkpoints.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <fstream>

#include "core/error.h"
#include "core/text.h"
#include "model/backbone.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "model_test_util.h"
#include "test_util.h"

namespace toi::model {
namespace {

StateDict state_of(const torch::nn::Module& m) {
  StateDict s;
  for (const auto& p : m.named_parameters()) s[p.key()] = p.value().detach().clone();
  for (const auto& b : m.named_buffers()) s[b.key()] = b.value().detach().clone();
  return s;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(PthFile, TorchvisionNamesRoundTripIntoABackbone) {
  test::TempDir dir;
  torch::manual_seed(1);
  ResNet18Backbone source(8);
  StateDict s = state_of(*source);
  ASSERT_TRUE(s.count("layer2.0.downsample.0.weight"));  // torchvision's names
  ASSERT_TRUE(s.count("bn1.num_batches_tracked"));
  s["fc.weight"] = torch::randn({1000, 512});  // a classifier, as in torchvision's file: ignored
  s["fc.bias"] = torch::randn({1000});
  write_state_dict_file(dir / "r18.pth", s);

  ResNet18Backbone target(8);
  load_torchvision_resnet18(dir / "r18.pth", *target);
  for (const auto& [k, v] : state_of(*target)) EXPECT_TRUE(torch::equal(v, s.at(k))) << k;
}

TEST(PthFile, WrongShapeMissingAndUnexpectedKeysAreNamed) {
  test::TempDir dir;
  ResNet18Backbone source(8);
  StateDict good = state_of(*source);

  StateDict wrong = good;
  wrong["layer3.1.conv2.weight"] = torch::zeros({32, 32, 1, 1});
  write_state_dict_file(dir / "wrong.pth", wrong);
  std::string msg = error_of([&] { load_torchvision_resnet18(dir / "wrong.pth", *ResNet18Backbone(8)); });
  EXPECT_NE(msg.find("layer3.1.conv2.weight: file [32, 32, 1, 1] vs model [32, 32, 3, 3]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("wrong.pth"), std::string::npos) << msg;

  StateDict missing = good;
  missing.erase("layer1.0.bn2.running_var");
  write_state_dict_file(dir / "missing.pth", missing);
  msg = error_of([&] { load_torchvision_resnet18(dir / "missing.pth", *ResNet18Backbone(8)); });
  EXPECT_NE(msg.find("missing keys (1): layer1.0.bn2.running_var [8]"), std::string::npos) << msg;

  StateDict extra = good;
  extra["layer5.0.conv1.weight"] = torch::zeros({2});
  write_state_dict_file(dir / "extra.pth", extra);
  msg = error_of([&] { load_torchvision_resnet18(dir / "extra.pth", *ResNet18Backbone(8)); });
  EXPECT_NE(msg.find("unexpected keys (1): layer5.0.conv1.weight [2]"), std::string::npos) << msg;

  // A width-64 file into a width-8 backbone: every tensor is named.
  msg = error_of([&] { load_state_dict(*ResNet18Backbone(8), state_of(*ResNet18Backbone(16)), "w16"); });
  EXPECT_NE(msg.find("wrong shapes (100)"), std::string::npos) << msg;
}

TEST(PthFile, NotATorchFileFails) {
  test::TempDir dir;
  std::ofstream(dir / "junk.pth") << "hello";
  EXPECT_THROW(read_state_dict_file(dir / "junk.pth"), Error);
}

TEST(Checkpoint, RoundTripAndMismatchedConfig) {
  test::TempDir dir;
  torch::manual_seed(2);
  ModelConfig c = test::tiny_config();
  ImportanceNet a(c);
  save_checkpoint(dir / "ckpt.bin", *a, "model:\n  hidden: 32\n", std::string("\x00\x01state", 7));
  EXPECT_FALSE(std::filesystem::exists(dir / "ckpt.bin.tmp"));
  CheckpointContents info = read_checkpoint_contents(dir / "ckpt.bin");
  EXPECT_EQ(info.version, kCheckpointVersion);
  EXPECT_EQ(info.config_yaml, "model:\n  hidden: 32\n");
  EXPECT_EQ(info.training_state, std::string("\x00\x01state", 7));

  torch::manual_seed(3);
  ImportanceNet b(c);
  load_checkpoint(dir / "ckpt.bin", *b);
  StateDict sa = state_of(*a), sb = state_of(*b);
  for (const auto& [k, v] : sa) EXPECT_TRUE(torch::equal(v, sb.at(k))) << k;

  ModelConfig other = c;
  other.use_trg = false;
  other.hidden = 16;
  ImportanceNet d(other);
  std::string msg = error_of([&] { load_checkpoint(dir / "ckpt.bin", *d); });
  EXPECT_NE(msg.find("unexpected keys"), std::string::npos) << msg;
  EXPECT_NE(msg.find("trg.gate.weight [1, 32]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("wrong shapes"), std::string::npos) << msg;
  EXPECT_NE(msg.find("oie.mlp_hidden.weight: file [16, 32] vs model [16, 16]"), std::string::npos) << msg;
}

// ---- files written by PyTorch 1.13 / torchvision 0.14 --------------------------------------
std::string torch_dir() { return test::shared_data_dir() + "/torch/"; }

void expect_matches_json(const StateDict& s) {
  auto json = nlohmann::json::parse(read_file(torch_dir() + "resnet18_w8_torchvision_names.json"));
  EXPECT_EQ(s.size(), json.size());
  for (const auto& [key, info] : json.items()) {
    ASSERT_TRUE(s.count(key)) << key;
    const torch::Tensor& t = s.at(key);
    EXPECT_EQ(t.sizes().vec(), info["shape"].get<std::vector<int64_t>>()) << key;
    EXPECT_EQ(info["dtype"].get<std::string>(), t.scalar_type() == torch::kLong ? "int64" : "float32") << key;
    const double sum = t.to(torch::kDouble).sum().item<double>();
    EXPECT_NEAR(sum, info["sum"].get<double>(), 1e-4 * (1.0 + std::abs(sum))) << key;
    EXPECT_NEAR(t.flatten()[0].item<double>(), info["first"].get<double>(), 1e-7) << key;
  }
}

TEST(RealDataPthFile, ZipFormatOrderedDictMatchesTheJson) {
  TOI_REQUIRE_SHARED_DATA();
  expect_matches_json(read_state_dict_file(torch_dir() + "resnet18_w8_torchvision_names.pth"));
}

TEST(RealDataPthFile, LegacyFormatMatchesTheJson) {
  TOI_REQUIRE_SHARED_DATA();
  expect_matches_json(read_state_dict_file(torch_dir() + "resnet18_w8_torchvision_names_legacy.pth"));
}

TEST(RealDataPthFile, LoadedWidth8BackboneReproducesPyTorchLayer4) {
  TOI_REQUIRE_SHARED_DATA();
  ResNet18Backbone backbone(8);
  load_torchvision_resnet18(torch_dir() + "resnet18_w8_torchvision_names.pth", *backbone);
  backbone->eval();
  StateDict check = read_state_dict_file(torch_dir() + "resnet18_w8_forward_check.pt");
  ASSERT_EQ(check.at("input").sizes(), (std::vector<int64_t>{1, 3, 64, 64}));
  torch::NoGradGuard no_grad;
  for (bool channels_last : {false, true}) {
    torch::Tensor x = check.at("input");
    if (channels_last) x = x.contiguous(at::MemoryFormat::ChannelsLast);
    torch::Tensor y = backbone->forward(x);
    EXPECT_LT((y - check.at("layer4")).abs().max().item<float>(), 1e-4) << channels_last;
  }
}

}  // namespace
}  // namespace toi::model
