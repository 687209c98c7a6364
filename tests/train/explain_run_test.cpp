// Reasons of trained runs (src/run/explain.h): training writes the cue reference, a run's row
// scorer is the run (it gives score_run_clips_raw's scores from the feature rows), and every
// object's contributions plus bias are the log-odds of its score, for the trees (TreeSHAP), the
// image-free network and the rank-mean ensemble of both (group Shapley values).
#include "run/explain.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/fs.h"
#include "data/dataset.h"
#include "run/run_scoring.h"
#include "test_util.h"
#include "train/run_data.h"
#include "train/trainer.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

class ExplainRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    test::write_toi_annotations(*dir_ / "ann", 3, 10);
    make_dirs(*dir_ / "cfg");
    const std::string data = "data:\n  clip_length: 4\n  split: drives\n  test_drives: ['0002']\n";
    atomic_write(*dir_ / "cfg/xgb.yaml", data + "model:\n  kind: xgboost\nbaseline:\n  xgb_trees: 20\ntrain:\n  threads: 1\n");
    atomic_write(*dir_ / "cfg/net.yaml", data +
                 "model:\n  image_free: true\n  use_geometry: false\n  use_trg: false\n  box_features: 28\n"
                 "  box_ensemble: 2\n  hidden: 16\n  oie_hidden: 8\n  heads: 2\n"
                 "train:\n  epochs: 2\n  batch_size: 4\n  lr: 0.01\n  optimizer: adamw\n  threads: 1\n  eval_every: 0\n");
    atomic_write(*dir_ / "cfg/pair.yaml", data + "model:\n  kind: ensemble\n  members: [net.yaml, xgb.yaml]\n"
                 "  combine: rank_mean\n  smooth: 0.8\n");
    // The same pair on the 31 columns of baseline.cue_features, and a pair that mixes the widths.
    atomic_write(*dir_ / "cfg/net_cues.yaml", "inherit: net.yaml\nmodel:\n  box_features: 31\n");
    atomic_write(*dir_ / "cfg/xgb_cues.yaml", "inherit: xgb.yaml\nbaseline:\n  cue_features: true\n");
    atomic_write(*dir_ / "cfg/pair_cues.yaml", data + "model:\n  kind: ensemble\n  members: [net_cues.yaml, xgb_cues.yaml]\n"
                 "  combine: rank_mean\n");
    atomic_write(*dir_ / "cfg/mixed.yaml", data + "model:\n  kind: ensemble\n  members: [net.yaml, xgb_cues.yaml]\n");
    for (const char* run : {"pair", "pair_cues"}) {
      TrainRequest r;
      r.sources.annotations_dir = *dir_ / "ann";
      r.run_dir = *dir_ / run;
      TrainHooks hooks;
      hooks.progress = false;
      run_training(load_config(*dir_ / ("cfg/" + std::string(run) + ".yaml")), r, hooks);
    }
  }
  static void TearDownTestSuite() { delete dir_; }

  // The run's test clips (split.txt) and drives.
  struct Clips {
    RunData data;
    std::vector<const data::Clip*> test;
  };
  static Clips clips_of(const ExperimentConfig& config, const std::string& run) {
    Clips c;
    DataSources sources;
    sources.annotations_dir = *dir_ / "ann";
    c.data = load_run_data(config, sources, run + "/split.txt");
    c.test = pointers(c.data.test_clips);
    return c;
  }

  static test::TempDir* dir_;
};
test::TempDir* ExplainRun::dir_ = nullptr;

TEST_F(ExplainRun, TrainingWritesEachMembersCueReference) {
  for (const char* m : {"pair/members/1", "pair/members/2", "pair_cues/members/1", "pair_cues/members/2"}) {
    const auto ref = run::read_cue_reference(*dir_ / m);
    EXPECT_EQ(ref.feature_names.size(), std::string(m).find("cues") == std::string::npos ? 28u : 31u) << m;
    EXPECT_GT(ref.objects, 0) << m;
  }
  EXPECT_FALSE(file_exists(*dir_ / "pair/cue_reference.json"));  // the ensemble reads member 1's
  EXPECT_THROW(run::read_cue_reference(*dir_ / "cfg"), Error);
}

TEST_F(ExplainRun, RowScorersGiveTheRunsOwnScores) {
  for (const char* run : {"pair/members/1", "pair/members/2", "pair", "pair_cues"}) {
    const std::string dir = *dir_ / run;
    const ExperimentConfig config = load_config(dir + "/config.yaml");
    const Clips c = clips_of(config, dir);
    const auto rows = run::explained_rows(run::open_explained_run(config, dir), c.data.drives, c.test);
    const auto from_rows = run::run_row_scorer(run::open_explained_run(config, dir))(rows.table, rows.yaw_rate_deg_s);
    const auto scored = run::score_run_clips_raw(config, dir, c.data.drives, c.test);
    ASSERT_EQ(from_rows.size(), scored.size()) << run;
    for (size_t i = 0; i < scored.size(); ++i) EXPECT_NEAR(from_rows[i], scored[i].score, 1e-5) << run << " " << i;
  }
}

TEST_F(ExplainRun, ContributionsAddUpToEveryScore) {
  for (const char* run : {"pair/members/1", "pair/members/2", "pair", "pair_cues/members/1", "pair_cues"}) {
    const std::string dir = *dir_ / run;
    const ExperimentConfig config = load_config(dir + "/config.yaml");
    const Clips c = clips_of(config, dir);
    const run::RunExplanation e = run::explain_run_clips(run::open_explained_run(config, dir), c.data.drives, c.test);
    EXPECT_EQ(e.method, config.model.kind == "xgboost" ? "tree_shap" : "cue_shapley") << run;
    const auto scored = run::score_run_clips_raw(config, dir, c.data.drives, c.test);
    ASSERT_EQ(e.objects.size(), scored.size());
    for (size_t i = 0; i < scored.size(); ++i) {
      ASSERT_EQ(e.objects[i].cues.size(), baselines::cue_names().size());
      EXPECT_NEAR(e.objects[i].total(), baselines::logit(scored[i].score), 1e-4) << run << " " << i;
    }
  }
}

TEST_F(ExplainRun, WhichModelsHaveReasonsAndWhyNot) {
  const ExperimentConfig paper;  // DISG + TRG: guidance_ablation
  EXPECT_TRUE(run::explain_unsupported(run::open_explained_run(paper)).empty());
  ExperimentConfig geometry;     // image-free on box trajectories only: nothing to attribute
  geometry.model.image_free = true;
  geometry.model.use_geometry = true;
  geometry.model.use_trg = false;
  EXPECT_NE(run::explain_unsupported(run::open_explained_run(geometry)).find("neither"), std::string::npos);
  ExperimentConfig ohnbar;
  ohnbar.model.kind = "ohnbar";
  EXPECT_FALSE(run::explain_unsupported(run::open_explained_run(ohnbar)).empty());
  EXPECT_TRUE(run::explain_unsupported(run::open_explained_run(load_config(*dir_ / "cfg/pair.yaml"))).empty());
  EXPECT_NE(run::explain_unsupported(run::open_explained_run(load_config(*dir_ / "cfg/mixed.yaml"))).find("cue_features"), std::string::npos);
  const Clips c = clips_of(load_config(*dir_ / "pair/config.yaml"), *dir_ / "pair");
  EXPECT_THROW(run::explain_run_clips(run::open_explained_run(geometry, *dir_ / "pair"), c.data.drives, c.test), Error);
  EXPECT_THROW(run::explain_run_clips(run::open_explained_run(paper, *dir_ / "pair"), c.data.drives, c.test), Error);  // no checkpoint
}

}  // namespace
}  // namespace toi::train
