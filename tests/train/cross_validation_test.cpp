// `toi cv` (src/train/cross_validation.h): folds, resumption, and box-level baselines in the
// same harness (src/train/baseline_run.h).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/dataset.h"
#include "data/split.h"
#include "test_util.h"
#include "toi_process.h"
#include "run/run_folder.h"
#include "train/baseline_run.h"
#include "train/cross_validation.h"
#include "train/evaluate_run.h"
#include "train/trainer.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

// Drives with given numbers of important / unimportant rows (one frame per row pair).
std::vector<data::Drive> counted_drives(const std::vector<std::pair<int, int>>& counts) {
  std::vector<data::Drive> drives;
  for (size_t d = 0; d < counts.size(); ++d) {
    data::Drive drive;
    char id[24];  // room for any size_t: GCC warns of truncation otherwise
    std::snprintf(id, sizeof id, "%04zu", d + 1);
    drive.id = id;
    int frame = 0;
    for (int i = 0; i < counts[d].first; ++i) drive.rows.push_back({frame++, 1, {0, 0, 9, 9}, 1});
    for (int i = 0; i < counts[d].second; ++i) drive.rows.push_back({frame++, 2, {0, 0, 9, 9}, 0});
    drives.push_back(drive);
  }
  return drives;
}

TEST(MakeFolds, EveryDriveOnceBalancedAndSeeded) {
  const auto drives = counted_drives({{9, 1}, {8, 5}, {1, 40}, {2, 2}, {7, 0}, {0, 30}, {3, 3}});
  const auto folds = make_folds(drives, 3, 0);
  ASSERT_EQ(folds.size(), 3u);
  std::multiset<std::string> seen;
  for (const auto& f : folds) seen.insert(f.begin(), f.end());
  EXPECT_EQ(seen.size(), drives.size());
  for (const auto& d : drives) EXPECT_EQ(seen.count(d.id), 1u) << d.id;
  // Positives 9 8 7 3 2 1 0 over 3 folds: greedy gives 10 / 10 / 10 in some order.
  for (const auto& f : folds) {
    int positives = 0;
    for (const auto& id : f)
      for (const auto& d : drives)
        if (d.id == id)
          for (const auto& r : d.rows) positives += r.label;
    EXPECT_EQ(positives, 10);
  }
  EXPECT_EQ(make_folds(drives, 3, 0), folds);  // deterministic
}

TEST(MakeFolds, RefusesMoreFoldsThanDrivesWithAnImportantObject) {
  const auto drives = counted_drives({{1, 1}, {0, 5}, {2, 0}});
  EXPECT_NO_THROW(make_folds(drives, 2, 0));
  try {
    make_folds(drives, 3, 0);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than the 2 drives with an important object"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(make_folds(drives, 1, 0), Error);
}

class CrossValidation : public ::testing::Test {
 protected:
  void SetUp() override {
    test::write_toi_annotations(tmp_ / "ann", 4, 8);
    config_ = test::tiny_image_free_config();
    config_.data.test_drives.clear();
    config_.train.epochs = 2;
    config_.eval.bootstrap = 200;
  }
  CvRequest request(const std::string& out, int seeds = 1) const {
    CvRequest r;
    r.sources.annotations_dir = tmp_ / "ann";
    r.folds = 2;
    r.seeds = seeds;
    r.out_dir = tmp_ / out;
    r.hooks.progress = false;
    return r;
  }
  test::TempDir tmp_;
  ExperimentConfig config_;
};

// cv.json without the run folders (which name the output folder).
nlohmann::json comparable(const std::string& path) {
  auto j = nlohmann::json::parse(read_file(path));
  for (auto& f : j["folds"]) f.erase("run");
  return j;
}

TEST_F(CrossValidation, TestsEveryDriveOncePerSeedWithoutLeakage) {
  const CvResult r = run_cross_validation(config_, request("cv", 2));
  ASSERT_EQ(r.runs.size(), 4u);
  for (int seed : {0, 1}) {
    std::multiset<std::string> tested;
    for (const auto& f : r.runs) {
      if (f.seed != seed) continue;
      tested.insert(f.test_drives.begin(), f.test_drives.end());
      const data::Split split = data::read_split(f.run_dir + "/split.txt");
      std::set<std::string> train_drives, test_drives;
      for (const auto& k : split.train) train_drives.insert(k.first);
      for (const auto& k : split.test) test_drives.insert(k.first);
      EXPECT_EQ(test_drives, std::set<std::string>(f.test_drives.begin(), f.test_drives.end()));
      for (const auto& d : test_drives) EXPECT_EQ(train_drives.count(d), 0u) << d;
    }
    EXPECT_EQ(tested, (std::multiset<std::string>{"0001", "0002", "0003", "0004"}));
  }
  const auto j = nlohmann::json::parse(read_file(tmp_ / "cv/cv.json"));
  for (const char* key : {"pooled", "mean_ap", "std_ap", "folds", "config"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["pooled"]["objects"], 2 * 4 * 8 * 3);  // 2 seeds x 4 drives x 8 frames x 3 objects
  ASSERT_TRUE(j["pooled"]["ap_ci95"].is_array());
  EXPECT_EQ(j["folds"].size(), 4u);
  EXPECT_TRUE(file_exists(tmp_ / "cv/folds.txt"));
  EXPECT_TRUE(file_exists(tmp_ / "cv/cv.md"));
}

TEST_F(CrossValidation, ARestartedRunReadsFinishedFoldsAndGivesTheSameNumbers) {
  run_cross_validation(config_, request("a"));
  run_cross_validation(config_, request("b"));
  // As if killed during fold 2: its run folder is gone.
  std::filesystem::remove_all(tmp_ / "b/seed0/fold2");
  std::filesystem::remove(tmp_ / "b/cv.json");
  run_cross_validation(config_, request("b"));
  EXPECT_EQ(comparable(tmp_ / "a/cv.json"), comparable(tmp_ / "b/cv.json"));
  // Another fold assignment in the same folder is refused.
  ExperimentConfig other = config_;
  other.data.split_seed = 5;
  auto r = request("b");
  r.folds = 3;
  EXPECT_THROW(run_cross_validation(other, r), Error);
}

TEST_F(CrossValidation, PairedWithAnotherRunGivesTheDifferenceAndItsCi) {
  ExperimentConfig area = config_;
  area.model.kind = "heuristic";
  area.baseline.heuristic = "area";
  run_cross_validation(area, request("area"));
  ExperimentConfig bottom = area;
  bottom.baseline.heuristic = "corridor";
  auto r = request("corridor");
  r.paired_with = tmp_ / "area";
  const CvResult c = run_cross_validation(bottom, r);
  ASSERT_TRUE(c.paired.has_value());
  EXPECT_NEAR(c.paired->ap - c.paired->other_ap, c.pooled.overall.ap - c.paired->other_ap, 1e-12);
  EXPECT_LE(c.paired->difference_ci.lo, c.paired->difference_ci.hi);
  // With itself: exactly zero.
  r = request("area2");
  r.paired_with = tmp_ / "area";
  const CvResult same = run_cross_validation(area, r);
  EXPECT_EQ(same.paired->difference_ci.lo, 0.0);
  EXPECT_EQ(same.paired->difference_ci.hi, 0.0);
  EXPECT_TRUE(nlohmann::json::parse(read_file(tmp_ / "area2/cv.json")).contains("paired"));
  EXPECT_THROW(read_cv_scores(tmp_ / "nothing"), Error);
}

TEST_F(CrossValidation, BaselineKindRunsInTheSameHarness) {
  ExperimentConfig c = config_;
  c.model.kind = "heuristic";
  c.baseline.heuristic = "area";
  const CvResult r = run_cross_validation(c, request("h"));
  ASSERT_EQ(r.runs.size(), 2u);
  // In the fixture the important object is the large box at the bottom centre.
  EXPECT_GT(r.pooled.overall.ap, 0.99);
  EXPECT_TRUE(file_exists(r.runs[0].run_dir + "/model.json"));
  EXPECT_TRUE(file_exists(r.runs[0].run_dir + "/eval/scores.csv"));
}

TEST_F(CrossValidation, ARunOfOneKindIsRefusedUnderAnother) {
  ExperimentConfig c = config_;
  c.data.test_drives = {"0002"};
  c.model.kind = "heuristic";
  TrainRequest train;
  train.sources.annotations_dir = tmp_ / "ann";
  train.run_dir = tmp_ / "run";
  TrainHooks hooks;
  hooks.progress = false;
  run_training(c, train, hooks);
  EvalRequest eval;
  eval.run_dir = train.run_dir;
  eval.sources = train.sources;
  eval.progress = false;
  EXPECT_GT(evaluate_run(c, eval).evaluation.overall.ap, 0.99);
  ExperimentConfig logreg = c;
  logreg.model.kind = "logreg";
  try {
    evaluate_run(logreg, eval);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("kind 'heuristic'"), std::string::npos) << e.what();
  }
  ExperimentConfig net = c;
  net.model.kind = "importance_net";
  EXPECT_THROW(evaluate_run(net, eval), Error);
  EXPECT_THROW(run_training(net, train, hooks), Error);
  // And an unknown kind is a config error naming the key.
  ExperimentConfig any;
  try {
    apply_override(any, "model.kind=yolo9000");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("model.kind"), std::string::npos) << e.what();
  }
}

using test::run_toi;

TEST_F(CrossValidation, JsonOnStdoutIsJsonAlone) {
  ExperimentConfig c = config_;
  c.model.kind = "heuristic";
  atomic_write(tmp_ / "h.yaml", to_yaml(c));
  ASSERT_EQ(run_toi({"cv", "--config", tmp_ / "h.yaml", "--annotations", tmp_ / "ann", "--folds",
                     "2", "--out", tmp_ / "h", "--json"},
                    {}, tmp_ / "stdout.json"),
            0);
  const auto j = nlohmann::json::parse(read_file(tmp_ / "stdout.json"));  // log lines: stderr
  EXPECT_EQ(j, nlohmann::json::parse(read_file(tmp_ / "h/cv.json")));
  EXPECT_EQ(j["k"], 2);
}

TEST_F(CrossValidation, KilledBySigkillAndRestartedEqualsUninterrupted) {
  atomic_write(tmp_ / "config.yaml", to_yaml(config_));
  auto args = [&](const std::string& out) {
    return std::vector<std::string>{"cv", "--config", tmp_ / "config.yaml", "--annotations",
                                    tmp_ / "ann", "--folds", "2", "--seeds", "1", "--out",
                                    tmp_ / out, "--quiet"};
  };
  ASSERT_EQ(run_toi(args("full"), {}, "/dev/null"), 0);
  // 2 training drives x 8 clips / batch 2 = 8 steps an epoch: killed in epoch 2 of fold 1.
  const int killed = run_toi(args("killed"), {"TOI_FAULT_SIGNAL_AFTER_STEP=11:KILL"}, "/dev/null");
  ASSERT_TRUE(WIFSIGNALED(killed)) << "status " << killed;
  EXPECT_FALSE(file_exists(tmp_ / "killed/cv.json"));
  ASSERT_EQ(run_toi(args("killed"), {}, "/dev/null"), 0);
  EXPECT_EQ(comparable(tmp_ / "full/cv.json"), comparable(tmp_ / "killed/cv.json"));
}

}  // namespace
}  // namespace toi::train

namespace toi::train {
namespace {

// Every configs/baselines/*.yaml trains with `toi train` and scores with `toi eval` on a small
// constructed set (the important object is the large one at the bottom centre). The box-level
// kinds fit once (one history line) and find it; the image-free Table 2 networks
// (*_boxes.yaml) train 3 epochs, and `toi eval` reproduces their last epoch's test AP.
TEST(BaselineConfigs, EveryOneTrainsAndEvaluates) {
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 3, 8);
  int seen = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(TOI_SOURCE_DIR) + "/configs/baselines")) {
    if (entry.path().extension() != ".yaml") continue;
    ++seen;
    ExperimentConfig c = load_config(entry.path().string());
    c.data.split = "drives";
    c.data.test_drives = {"0003"};
    c.data.clip_length = 4;
    c.baseline.mlp_epochs = 20;
    c.train.threads = 1;
    const bool network = !run::is_box_baseline(c.model);
    if (network) c.train.epochs = 3;
    TrainRequest train;
    train.sources.annotations_dir = tmp / "ann";
    train.run_dir = tmp / entry.path().stem().string();
    TrainHooks hooks;
    hooks.progress = false;
    const TrainResult r = run_training(c, train, hooks);
    ASSERT_EQ(r.history.size(), network ? 3u : 1u) << entry.path();
    EXPECT_TRUE(r.history.back().evaluated) << entry.path();
    EvalRequest eval;
    eval.run_dir = train.run_dir;
    eval.sources = train.sources;
    eval.progress = false;
    const auto scored = evaluate_run(c, eval);
    EXPECT_EQ(scored.evaluation.overall.objects, 8 * 3) << entry.path();
    EXPECT_NEAR(scored.evaluation.overall.ap, r.history.back().test.ap, 1e-9) << entry.path();
    if (!network) {
      EXPECT_GT(scored.evaluation.overall.ap, 0.99) << entry.path();
    }
  }
  EXPECT_EQ(seen, 8 + 5);
}

}  // namespace
}  // namespace toi::train
