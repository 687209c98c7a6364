// SIGKILL while model::save_checkpoint writes (issue 8): the previous checkpoint stays whole and
// loadable, only the writer's temporary is left beside it, and a half-written file is never read
// as whole. (Killing `toi train` itself mid-epoch and resuming it to the uninterrupted result is
// test_train ResumeProcess.SigkillMidEpochThenResumeEqualsUninterrupted.)
#include <gtest/gtest.h>

#include <torch/torch.h>

#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "fault_util.h"
#include "model/weights.h"
#include "test_util.h"

namespace toi {
namespace {

// A model whose checkpoint takes a while to write: 8 M floats (32 MiB).
struct Big : torch::nn::Module {
  torch::Tensor w;
  explicit Big(float value) { w = register_parameter("w", torch::full({8 << 20}, value)); }
};

TEST(FaultKill, SaveCheckpointKilledMidWriteLeavesThePreviousLoadable) {
  test::TempDir dir;
  const std::string path = dir / "checkpoint.pt";
  Big previous(1.0f);
  model::save_checkpoint(path, previous, "epoch: 1\n", "state 1");
  const size_t full = read_file(path).size();
  Big next(2.0f);
  int killed_mid_write = 0;
  for (int attempt = 0; attempt < 8 && killed_mid_write < 1; ++attempt) {
    const auto r = test::kill_while_writing(path, full, [&] { model::save_checkpoint(path, next, "epoch: 2\n", "state 2"); });
    if (r.child_finished_first) model::save_checkpoint(path, previous, "epoch: 1\n", "state 1");  // start again
    killed_mid_write += r.killed_while_incomplete;
    // Whatever the moment of the kill, the final name holds a whole checkpoint: the previous one.
    Big loaded(0.0f);
    const auto contents = model::load_checkpoint(path, loaded);
    EXPECT_EQ(contents.config_yaml, "epoch: 1\n");
    EXPECT_EQ(contents.training_state, "state 1");
    EXPECT_TRUE(torch::equal(loaded.w, previous.w));
    for (const auto& name : test::list_dir(dir.str()))
      EXPECT_TRUE(name == "checkpoint.pt" || name.rfind("checkpoint.pt.tmp.", 0) == 0) << name;
  }
  EXPECT_GE(killed_mid_write, 1) << "no kill landed while the temporary was being written";
  // A half-written temporary is not a checkpoint: loading it is an error naming it.
  for (const auto& name : test::list_dir(dir.str())) {
    if (name == "checkpoint.pt") continue;
    Big loaded(0.0f);
    EXPECT_THROW(model::load_checkpoint(dir / name, loaded), Error) << name;
  }
  model::save_checkpoint(path, next, "epoch: 2\n", "state 2");  // the next save succeeds
  Big loaded(0.0f);
  EXPECT_EQ(model::load_checkpoint(path, loaded).config_yaml, "epoch: 2\n");
  EXPECT_TRUE(torch::equal(loaded.w, next.w));
}

}  // namespace
}  // namespace toi
