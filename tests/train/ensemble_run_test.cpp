// model.kind: ensemble (src/train/ensemble_run.h): members of any kind trained by their own
// trainers in one run folder, combined by probability or rank mean, in every command's harness.
#include "train/ensemble_run.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "test_util.h"
#include "train/cross_validation.h"
#include "train/evaluate_run.h"
#include "run/ensemble_scoring.h"
#include "run/run_scoring.h"
#include "train/trainer.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

class Ensemble : public ::testing::Test {
 protected:
  void SetUp() override {
    test::write_toi_annotations(tmp_ / "ann", 4, 8);
    // Member files in their own folder; the ensemble names them relative to itself.
    make_dirs(tmp_ / "cfg/members");
    atomic_write(tmp_ / "cfg/members/area.yaml",
                 "model:\n  kind: heuristic\nbaseline:\n  heuristic: area\n");
    atomic_write(tmp_ / "cfg/members/logreg.yaml", "model:\n  kind: logreg\n");
    atomic_write(tmp_ / "cfg/ensemble.yaml",
                 "name: pair\ndata:\n  clip_length: 4\n  split: drives\n  test_drives: ['0002']\n"
                 "eval:\n  pr_curve: false\n  bootstrap: 100\n"
                 "model:\n  kind: ensemble\n  members: [members/area.yaml, members/logreg.yaml]\n");
  }
  TrainRequest request(const std::string& run) const {
    TrainRequest r;
    r.sources.annotations_dir = tmp_ / "ann";
    r.run_dir = tmp_ / run;
    return r;
  }
  std::vector<eval::ScoredObject> evaluated(const ExperimentConfig& config, const std::string& run) const {
    EvalRequest e;
    e.run_dir = run;
    e.sources.annotations_dir = tmp_ / "ann";
    e.progress = false;
    return evaluate_run(config, e).objects;
  }
  test::TempDir tmp_;
  TrainHooks hooks_{false, true, {}};
};

TEST_F(Ensemble, MembersAreResolvedAgainstTheFileThatNamesThem) {
  const ExperimentConfig c = load_config(tmp_ / "cfg/ensemble.yaml");
  ASSERT_EQ(c.model.members.size(), 2u);
  EXPECT_EQ(c.model.members[0], std::filesystem::absolute(tmp_ / "cfg/members/area.yaml").lexically_normal().string());
  const ExperimentConfig m = run::member_config(c, 1);
  EXPECT_EQ(m.model.kind, "logreg");
  EXPECT_EQ(m.data.test_drives, c.data.test_drives);  // the ensemble's data and eval sections
  EXPECT_EQ(m.data.clip_length, 4);
  EXPECT_FALSE(m.eval.pr_curve);
  EXPECT_THROW(run::member_config(c, 2), Error);
  ExperimentConfig missing = c;
  missing.model.members[1] = tmp_ / "cfg/none.yaml";
  EXPECT_THROW(run::member_config(missing, 1), Error);
  ExperimentConfig empty = c;
  empty.model.members.clear();
  EXPECT_THROW(run_training(empty, request("empty"), hooks_), Error);
}

TEST_F(Ensemble, TrainsEveryMemberAndScoresTheMeanOfTheirProbabilities) {
  const ExperimentConfig c = load_config(tmp_ / "cfg/ensemble.yaml");
  const TrainResult r = run_training(c, request("run"), hooks_);
  ASSERT_EQ(r.history.size(), 1u);
  for (const char* f : {"config.yaml", "split.txt", "metrics.jsonl", "ensemble.json", "members/1/model.json",
                        "members/2/model.json"})
    EXPECT_TRUE(file_exists(tmp_ / (std::string("run/") + f))) << f;
  EXPECT_EQ(read_file(tmp_ / "run/split.txt"), read_file(tmp_ / "run/members/1/split.txt"));
  const auto both = evaluated(c, tmp_ / "run");
  const auto area = evaluated(load_config(tmp_ / "run/members/1/config.yaml"), tmp_ / "run/members/1");
  const auto logreg = evaluated(load_config(tmp_ / "run/members/2/config.yaml"), tmp_ / "run/members/2");
  ASSERT_EQ(both.size(), area.size());
  ASSERT_FALSE(both.empty());
  for (size_t i = 0; i < both.size(); ++i) {
    EXPECT_EQ(both[i].obj_id, area[i].obj_id);
    EXPECT_NEAR(both[i].score, 0.5 * (area[i].score + logreg[i].score), 1e-12);
  }
  // A second training without --resume is refused; with it, nothing is refitted.
  EXPECT_THROW(run_training(c, request("run"), hooks_), Error);
  const std::string before = read_file(tmp_ / "run/ensemble.json");
  TrainRequest again = request("run");
  again.resume = true;
  run_training(c, again, hooks_);
  EXPECT_EQ(read_file(tmp_ / "run/ensemble.json"), before);
  // Another kind's run folder is not read as an ensemble.
  ExperimentConfig logreg_config = load_config(tmp_ / "run/members/2/config.yaml");
  EXPECT_THROW(evaluated(c, tmp_ / "run/members/2"), Error);
  EXPECT_THROW(run_training(logreg_config, request("run"), hooks_), Error);
}

TEST_F(Ensemble, RankMeanIsMonotoneInTheMeanRankAndStaysOnTheProbabilityScale) {
  ExperimentConfig c = load_config(tmp_ / "cfg/ensemble.yaml");
  c.model.combine = "rank_mean";
  run_training(c, request("rank"), hooks_);
  const auto j = nlohmann::json::parse(read_file(tmp_ / "rank/ensemble.json"));
  ASSERT_EQ(j["members"].size(), 2u);
  std::vector<std::vector<double>> q;
  for (const auto& m : j["members"]) q.push_back(m["quantiles"].get<std::vector<double>>());
  const auto both = evaluated(c, tmp_ / "rank");
  const auto area = evaluated(load_config(tmp_ / "rank/members/1/config.yaml"), tmp_ / "rank/members/1");
  const auto logreg = evaluated(load_config(tmp_ / "rank/members/2/config.yaml"), tmp_ / "rank/members/2");
  for (size_t i = 0; i < both.size(); ++i) {
    const double u = 0.5 * (run::quantile_cdf(q[0], area[i].score) + run::quantile_cdf(q[1], logreg[i].score));
    EXPECT_NEAR(both[i].score, 0.5 * (run::quantile_inverse(q[0], u) + run::quantile_inverse(q[1], u)), 1e-12);
    EXPECT_GE(both[i].score, std::min(q[0].front(), q[1].front()) - 1e-12);
    EXPECT_LE(both[i].score, std::max(q[0].back(), q[1].back()) + 1e-12);
  }
}

TEST(Quantiles, CdfAndInverseAgreeAndHandleTies) {
  std::vector<double> scores;
  for (int i = 0; i < 101; ++i) scores.push_back(i / 100.0);
  const auto q = run::score_quantiles(scores);
  ASSERT_EQ(q.size(), 1001u);
  EXPECT_DOUBLE_EQ(q.front(), 0.0);
  EXPECT_DOUBLE_EQ(q.back(), 1.0);
  for (double x : {0.0, 0.1234, 0.5, 0.999, 1.0}) EXPECT_NEAR(run::quantile_cdf(q, x), x, 1e-9) << x;
  for (double u : {0.0, 0.25, 0.77, 1.0}) EXPECT_NEAR(run::quantile_inverse(q, u), u, 1e-9) << u;
  EXPECT_EQ(run::quantile_cdf(q, -1.0), 0.0);
  EXPECT_EQ(run::quantile_cdf(q, 2.0), 1.0);
  // Half the scores tied at 0: their CDF is the middle of the tied run.
  const auto tied = run::score_quantiles({0, 0, 0, 0, 1, 2, 3, 4});
  EXPECT_NEAR(run::quantile_cdf(tied, 0.0), 0.5 * (0 + 428) / 1000.0, 1e-9);
  EXPECT_THROW(run::score_quantiles({}), Error);
}

TEST_F(Ensemble, CrossValidatesWithEveryMemberOnTheFoldsSplit) {
  const ExperimentConfig c = load_config(tmp_ / "cfg/ensemble.yaml");
  CvRequest r;
  r.sources.annotations_dir = tmp_ / "ann";
  r.folds = 2;
  r.out_dir = tmp_ / "cv";
  r.hooks.progress = false;
  const CvResult cv = run_cross_validation(c, r);
  ASSERT_EQ(cv.runs.size(), 2u);
  for (const auto& f : cv.runs) {
    const ExperimentConfig member = load_config(f.run_dir + "/members/2/config.yaml");
    EXPECT_EQ(member.data.test_drives, f.test_drives);
    EXPECT_EQ(member.train.seed, f.seed);
  }
  EXPECT_GT(cv.pooled.overall.ap, 0.9);  // the fixture's important box is the large one
}

}  // namespace
}  // namespace toi::train
