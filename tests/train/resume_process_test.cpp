// The real `toi train` binary killed with SIGKILL mid-epoch (fault injection through
// TOI_FAULT_SIGNAL_AFTER_STEP) and resumed ends with the same weights and metrics as an
// uninterrupted run; SIGTERM checkpoints and exits with 128 + 15.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include "core/fs.h"
#include "core/text.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "test_util.h"
#include "toi_process.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

using test::run_toi;


class ResumeProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    test::write_toi_annotations(tmp_ / "ann", 2, 10);
    config_ = test::tiny_image_free_config();
    atomic_write(tmp_ / "config.yaml", to_yaml(config_));
  }
  std::vector<std::string> train_args(const std::string& run) const {
    return {"train", "--config", tmp_ / "config.yaml", "--annotations", tmp_ / "ann", "--out",
            tmp_ / run, "--quiet"};
  }
  test::TempDir tmp_;
  ExperimentConfig config_;
};

TEST_F(ResumeProcess, SigkillMidEpochThenResumeEqualsUninterrupted) {
  const int full = run_toi(train_args("full"));
  ASSERT_TRUE(WIFEXITED(full) && WEXITSTATUS(full) == 0) << "status " << full;
  // 5 steps an epoch, checkpoints every 2 steps: killed after step 8 (epoch 2, step 3), the
  // last checkpoint is step 6, so steps 7 and 8 are replayed.
  const int killed = run_toi(train_args("killed"), {"TOI_FAULT_SIGNAL_AFTER_STEP=8:KILL"});
  ASSERT_TRUE(WIFSIGNALED(killed)) << "status " << killed;
  EXPECT_EQ(WTERMSIG(killed), SIGKILL);
  EXPECT_EQ(test::metrics_without_time(tmp_ / "killed").size(), 1u);  // one epoch finished before the kill
  const int resumed = run_toi({"train", "--out", tmp_ / "killed", "--resume", "--annotations",
                               tmp_ / "ann", "--quiet"});
  ASSERT_TRUE(WIFEXITED(resumed) && WEXITSTATUS(resumed) == 0) << "status " << resumed;
  EXPECT_LE(test::checkpoint_max_abs_diff(tmp_ / "full/checkpoint.pt", tmp_ / "killed/checkpoint.pt",
                         config_.model),
            1e-6);
  EXPECT_EQ(test::metrics_without_time(tmp_ / "full"), test::metrics_without_time(tmp_ / "killed"));
}

TEST_F(ResumeProcess, SigtermCheckpointsAndExits143) {
  const int full = run_toi(train_args("full"));
  ASSERT_TRUE(WIFEXITED(full) && WEXITSTATUS(full) == 0);
  const int term = run_toi(train_args("term"), {"TOI_FAULT_SIGNAL_AFTER_STEP=7:TERM"});
  ASSERT_TRUE(WIFEXITED(term)) << "status " << term;
  EXPECT_EQ(WEXITSTATUS(term), 128 + SIGTERM);
  const auto state = model::read_checkpoint_contents(tmp_ / "term/checkpoint.pt");
  EXPECT_FALSE(state.training_state.empty());
  const int resumed =
      run_toi({"train", "--out", tmp_ / "term", "--resume", "--annotations", tmp_ / "ann", "--quiet"});
  ASSERT_TRUE(WIFEXITED(resumed) && WEXITSTATUS(resumed) == 0);
  EXPECT_LE(test::checkpoint_max_abs_diff(tmp_ / "full/checkpoint.pt", tmp_ / "term/checkpoint.pt", config_.model),
            1e-6);
  EXPECT_EQ(test::metrics_without_time(tmp_ / "full"), test::metrics_without_time(tmp_ / "term"));
}

TEST_F(ResumeProcess, EvalJsonHasTheKeys) {
  ASSERT_EQ(run_toi(train_args("e")), 0);
  const std::string out = tmp_ / "eval.json";
  // The JSON goes to stdout: redirect through a shell-free dup in the child.
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* f = std::fopen(out.c_str(), "w");
    dup2(fileno(f), STDOUT_FILENO);
    const std::string run = tmp_ / "e", ann = tmp_ / "ann";
    execl(TOI_BINARY, TOI_BINARY, "eval", "--run", run.c_str(), "--annotations", ann.c_str(),
          "--json", static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const auto j = nlohmann::json::parse(read_file(out));
  for (const char* k : {"ap", "f1", "acc", "objects"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["objects"], 30);
}

}  // namespace
}  // namespace toi::train
