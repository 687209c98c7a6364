// Data-parallel `toi train` over loopback (Gloo): 2 ranks with a global batch of 8 end where 1
// rank with a batch of 8 ends; a rank killed with SIGKILL stops the other with a clear error in
// bounded time and --resume continues; SIGTERM on one rank stops both at the same step; a resume
// with another world size or config, and ranks started with different configs, are clear errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>

#include "core/fs.h"
#include "core/text.h"
#include "test_util.h"
#include "toi_process.h"
#include "train/distributed.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

using test::run_toi;

constexpr int kTimeoutS = 20;  // train.distributed.timeout_s of these runs

bool exited_ok(int status) { return WIFEXITED(status) && WEXITSTATUS(status) == 0; }

class DistributedProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    // 3 drives of 12 frames, drive 0003 tested: 24 training clips, 3 steps of 8 an epoch.
    // SGD: AdamW divides by sqrt(v), which magnifies rounding differences of tiny gradients.
    test::write_toi_annotations(tmp_ / "ann", 3, 12);
    config_ = test::tiny_image_free_config();
    config_.data.test_drives = {"0003"};
    config_.train.batch_size = 8;
    config_.train.lr = 0.5;  // SGD that learns within 18 steps (test AP 1): no near-ties in the
    config_.train.epochs = 6;  // test scores, whose order a rounding difference could flip
    config_.train.distributed.timeout_s = kTimeoutS;
    atomic_write(tmp_ / "config.yaml", to_yaml(config_));
  }
  std::vector<std::string> train_args(const std::string& run, int nproc) const {
    std::vector<std::string> args = {"train", "--config", tmp_ / "config.yaml", "--annotations",
                                     tmp_ / "ann", "--out", tmp_ / run, "--quiet"};
    if (nproc > 1) args.insert(args.end(), {"--nproc", std::to_string(nproc)});
    return args;
  }
  std::vector<std::string> resume_args(const std::string& run, int nproc) const {
    std::vector<std::string> args = {"train", "--out", tmp_ / run, "--resume", "--annotations",
                                     tmp_ / "ann", "--quiet"};
    if (nproc > 1) args.insert(args.end(), {"--nproc", std::to_string(nproc)});
    return args;
  }
  test::TempDir tmp_;
  ExperimentConfig config_;
};

// Every field of each epoch equal, except the wall time; the loss terms within 1e-6 relative,
// because they are summed over the ranks' halves of each batch in another order.
void expect_same_metrics(const std::vector<nlohmann::json>& a, const std::vector<nlohmann::json>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t e = 0; e < a.size(); ++e)
    for (const auto& [key, value] : a[e].items()) {
      ASSERT_TRUE(b[e].contains(key)) << key;
      const bool loss = key.rfind("train_", 0) == 0;
      if (loss)
        EXPECT_NEAR(value.get<double>(), b[e][key].get<double>(),
                    1e-6 * std::max(1.0, std::abs(value.get<double>())))
            << "epoch " << e + 1 << " " << key;
      else
        EXPECT_EQ(value, b[e][key]) << "epoch " << e + 1 << " " << key;
    }
}

TEST_F(DistributedProcess, TwoRanksEndWithTheWeightsOfOneRank) {
  ASSERT_TRUE(exited_ok(run_toi(train_args("one", 1))));
  ASSERT_TRUE(exited_ok(run_toi(train_args("two", 2))));
  // Same steps on the same global batches: the gradients differ only by the summation order of
  // the two halves (float32 all-reduce), a few ulps a step.
  const double diff = test::checkpoint_max_abs_diff(tmp_ / "one/checkpoint.pt",
                                                    tmp_ / "two/checkpoint.pt", config_.model);
  std::printf("[ max |w_1rank - w_2ranks| = %.3g ]\n", diff);
  EXPECT_LE(diff, 1e-5);
  expect_same_metrics(test::metrics_without_time(tmp_ / "one"), test::metrics_without_time(tmp_ / "two"));
  // Rank 0 alone writes the run folder.
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(tmp_ / "two"))
    files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"checkpoint.pt", "config.yaml", "metrics.jsonl", "split.txt"}));
}

TEST_F(DistributedProcess, KilledRankStopsTheOtherThenResumeContinues) {
  ASSERT_TRUE(exited_ok(run_toi(train_args("full", 2))));
  // Rank 1 dies after global step 5 (epoch 2, step 2); the last checkpoint is step 4.
  const auto start = std::chrono::steady_clock::now();
  const int killed = run_toi(train_args("killed", 2),
                             {"TOI_FAULT_SIGNAL_AFTER_STEP=5:KILL", "TOI_FAULT_RANK=1"}, "",
                             tmp_ / "killed.log");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ killed run stopped after %.2f s ]\n", seconds);
  ASSERT_TRUE(WIFEXITED(killed)) << "status " << killed;
  EXPECT_EQ(WEXITSTATUS(killed), 128 + SIGKILL);  // the launcher reports the first failing rank
  EXPECT_LT(seconds, kTimeoutS);                  // noticed the dead peer, no hang
  const std::string log = read_file(tmp_ / "killed.log");
  EXPECT_NE(log.find("rank 1 exited with 137"), std::string::npos) << log;
  EXPECT_NE(log.find("another rank stopped or is unreachable"), std::string::npos) << log;

  // Resuming with another world size or config is refused, naming the difference.
  const int one_rank = run_toi(resume_args("killed", 1), {}, "", tmp_ / "one_rank.log");
  EXPECT_TRUE(WIFEXITED(one_rank) && WEXITSTATUS(one_rank) == 2);
  EXPECT_NE(read_file(tmp_ / "one_rank.log").find("trained by 2 rank(s), this command has 1"),
            std::string::npos);
  auto other = resume_args("killed", 2);
  other.insert(other.end(), {"--set", "train.lr=0.25"});
  const int other_config = run_toi(other, {}, "", tmp_ / "other_config.log");
  EXPECT_TRUE(WIFEXITED(other_config) && WEXITSTATUS(other_config) == 2);
  EXPECT_NE(read_file(tmp_ / "other_config.log").find("the config differs"), std::string::npos);

  ASSERT_TRUE(exited_ok(run_toi(resume_args("killed", 2))));
  EXPECT_LE(test::checkpoint_max_abs_diff(tmp_ / "full/checkpoint.pt", tmp_ / "killed/checkpoint.pt",
                                          config_.model),
            1e-6);
  EXPECT_EQ(test::metrics_without_time(tmp_ / "full"), test::metrics_without_time(tmp_ / "killed"));
}

TEST_F(DistributedProcess, SigtermOnOneRankStopsEveryRankAtTheSameStep) {
  ASSERT_TRUE(exited_ok(run_toi(train_args("full", 2))));
  // Rank 1 alone gets SIGTERM after step 7; the ranks agree on it in step 8's all-reduce, rank 0
  // checkpoints step 8, and both exit with 128 + 15.
  const int term = run_toi(train_args("term", 2), {"TOI_FAULT_SIGNAL_AFTER_STEP=7:TERM", "TOI_FAULT_RANK=1"});
  ASSERT_TRUE(WIFEXITED(term)) << "status " << term;
  EXPECT_EQ(WEXITSTATUS(term), 128 + SIGTERM);
  ASSERT_TRUE(exited_ok(run_toi(resume_args("term", 2))));
  EXPECT_LE(test::checkpoint_max_abs_diff(tmp_ / "full/checkpoint.pt", tmp_ / "term/checkpoint.pt",
                                          config_.model),
            1e-6);
  EXPECT_EQ(test::metrics_without_time(tmp_ / "full"), test::metrics_without_time(tmp_ / "term"));
}

TEST_F(DistributedProcess, RanksWithDifferentConfigsRefuseToTrain) {
  // Two ranks started by hand (as on two machines), rank 1 with another learning rate.
  const std::vector<std::string> env = {"WORLD_SIZE=2", "MASTER_ADDR=127.0.0.1",
                                        "MASTER_PORT=" + std::to_string(free_loopback_port())};
  auto with_rank = [&](int r) {
    auto e = env;
    e.push_back("RANK=" + std::to_string(r));
    return e;
  };
  auto args1 = train_args("mixed", 1);
  args1.insert(args1.end(), {"--set", "train.lr=0.02"});
  const pid_t r0 = test::spawn_toi(train_args("mixed", 1), with_rank(0), "", tmp_ / "r0.log");
  const pid_t r1 = test::spawn_toi(args1, with_rank(1), "", tmp_ / "r1.log");
  const int s0 = test::wait_toi(r0), s1 = test::wait_toi(r1);
  EXPECT_TRUE(WIFEXITED(s0) && WEXITSTATUS(s0) == 2) << s0;
  EXPECT_TRUE(WIFEXITED(s1) && WEXITSTATUS(s1) == 2) << s1;
  EXPECT_NE(read_file(tmp_ / "r0.log").find("has another config than rank 0"), std::string::npos)
      << read_file(tmp_ / "r0.log");
  EXPECT_FALSE(file_exists(tmp_ / "mixed/checkpoint.pt"));
}

// `toi train --nproc 2` of a kind that trains in one process (configs/boxes.yaml, an ensemble;
// an XGBoost baseline) is refused once, before any rank starts: no rank output, no run folder.
TEST_F(DistributedProcess, OneProcessKindsAreRefusedOnceBeforeRanksStart) {
  for (const std::string file : {"boxes.yaml", "baselines/xgboost.yaml"}) {
    const std::string run = tmp_ / ("refused_" + std::to_string(file.size()));
    const int status = run_toi({"train", "--config", std::string(TOI_SOURCE_DIR) + "/configs/" + file,
                                "--annotations", tmp_ / "ann", "--out", run, "--nproc", "2", "--quiet"},
                               {}, "", tmp_ / "refused.log");
    const std::string log = read_file(tmp_ / "refused.log");
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << file << ": " << status << "\n" << log;
    const std::string what = file == "boxes.yaml" ? "an ensemble trains its members" : "has no data-parallel training";
    const size_t first = log.find(what);
    EXPECT_NE(first, std::string::npos) << file << ": " << log;
    EXPECT_EQ(log.find(what, first + 1), std::string::npos) << file << ": printed more than once\n" << log;
    EXPECT_EQ(log.find("rank"), std::string::npos) << file << ": a rank started\n" << log;
    EXPECT_FALSE(std::filesystem::exists(run)) << file;
  }
}

}  // namespace
}  // namespace toi::train
