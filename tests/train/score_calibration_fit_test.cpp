// eval.calibration end to end (src/train/score_calibration_fit.h): a box-level baseline trained
// with a calibration fits it on out-of-fold scores of its training drives only, `toi eval`
// reports the same AP as without it, and the ECE before and after.
#include "train/score_calibration_fit.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "eval/metrics.h"
#include "eval/score_calibration.h"
#include "run/run_folder.h"
#include "run/run_scoring.h"
#include "test_util.h"
#include "train/cross_validation.h"
#include "train/evaluate_run.h"
#include "train/trainer.h"

namespace toi::train {
namespace {

// `drives` TOI files of `frames` frames, 4 tracks a frame: track k's box grows with k and the
// frame, and it is important with probability 0.1 + 0.2 (k - 1) (a fixed hash decides), so
// the box geometry ranks the objects but not perfectly, and the raw scores are not calibrated.
void write_noisy_annotations(const std::string& dir, int drives, int frames) {
  make_dirs(dir);
  for (int d = 0; d < drives; ++d) {
    char name[16];
    std::snprintf(name, sizeof name, "%04d", d + 1);
    std::string text;
    for (int f = 0; f < frames; ++f)
      for (int k = 1; k <= 4; ++k) {
        const unsigned hash = (static_cast<unsigned>(d) * 7919u + static_cast<unsigned>(f) * 104729u +
                               static_cast<unsigned>(k) * 1299709u) * 2654435761u;
        const int label = (hash >> 8) % 100 < static_cast<unsigned>(10 + 20 * (k - 1)) ? 1 : 0;
        const float w = 30.0f * k + 2.0f * f, x = 150.0f + 250.0f * (k - 1);
        char line[128];
        std::snprintf(line, sizeof line, "%d %d %.1f %.1f %.1f %.1f %d\n", f, k, x, 300.0f - w / 2, x + w, 300.0f,
                      label);
        text += line;
      }
    atomic_write(dir + "/" + name + ".txt", text);
  }
}

class ScoreCalibrationFit : public ::testing::Test {
 protected:
  void SetUp() override {
    write_noisy_annotations(tmp_ / "ann", 6, 14);
    config_.name = "logreg_calibrated";
    config_.model.kind = "logreg";
    config_.data.clip_length = 4;
    config_.data.split = "drives";
    config_.data.test_drives = {"0002"};
    config_.eval.bootstrap = 0;
    config_.eval.reasons = false;
    config_.eval.calibration_folds = 3;
    hooks_.progress = false;
  }
  TrainResult train(const ExperimentConfig& config, const std::string& run, bool resume = false) const {
    TrainRequest r;
    r.sources.annotations_dir = tmp_ / "ann";
    r.run_dir = tmp_ / run;
    r.resume = resume;
    return run_training(config, r, hooks_);
  }
  EvalRunResult evaluated(const ExperimentConfig& config, const std::string& run) const {
    EvalRequest e;
    e.run_dir = tmp_ / run;
    e.sources.annotations_dir = tmp_ / "ann";
    e.progress = false;
    return evaluate_run(config, e);
  }
  test::TempDir tmp_;
  ExperimentConfig config_;
  TrainHooks hooks_;
};

TEST_F(ScoreCalibrationFit, IsotonicFitsOnTrainingDrivesOnlyAndKeepsTheAp) {
  ExperimentConfig calibrated = config_;
  calibrated.eval.calibration = "isotonic";
  train(calibrated, "iso");
  train(config_, "plain");

  // The file, fitted on the out-of-fold scores of a CV over the 5 training drives.
  const std::string path = run::score_calibration_path(tmp_ / "iso");
  ASSERT_TRUE(file_exists(path));
  const auto map = eval::parse_calibration_json(read_file(path), path);
  EXPECT_EQ(map.method, "isotonic");
  const std::string folds = read_file(tmp_ / "iso/calibration/folds.txt");
  EXPECT_EQ(folds.find(" 0002 "), std::string::npos) << folds;  // the test drive is never scored for it
  for (const char* id : {"0001", "0003", "0004", "0005", "0006"}) EXPECT_NE(folds.find(id), std::string::npos) << id;
  int64_t training_objects = 0;
  for (const auto& o : read_cv_scores(tmp_ / "iso/calibration")) {
    EXPECT_NE(o.drive_id, "0002");
    ++training_objects;
  }
  EXPECT_EQ(map.objects, training_objects);
  // A run without calibration writes nothing of it.
  EXPECT_FALSE(file_exists(run::score_calibration_path(tmp_ / "plain")));
  EXPECT_FALSE(file_exists(tmp_ / "plain/calibration/folds.txt"));

  const EvalRunResult with = evaluated(calibrated, "iso");
  const EvalRunResult without = evaluated(config_, "plain");
  ASSERT_EQ(with.objects.size(), without.objects.size());
  EXPECT_EQ(with.evaluation.overall.ap, without.evaluation.overall.ap);
  EXPECT_GT(without.evaluation.overall.ap, 0.3);
  EXPECT_LT(without.evaluation.overall.ap, 0.99);
  for (size_t i = 0; i < with.objects.size(); ++i)
    EXPECT_EQ(with.objects[i].score, map.apply(without.objects[i].score)) << i;
  EXPECT_EQ(with.calibration.method, "isotonic");
  EXPECT_TRUE(std::isfinite(with.calibration.ece));
  EXPECT_TRUE(std::isfinite(with.calibration.ece_uncalibrated));
  EXPECT_EQ(with.calibration.ece_uncalibrated, without.calibration.ece);
  EXPECT_TRUE(std::isnan(without.calibration.ece_uncalibrated));

  // The outputs: metrics.json, report.md and the reliability diagram.
  const auto metrics = nlohmann::json::parse(read_file(tmp_ / "iso/eval/metrics.json"));
  EXPECT_EQ(metrics["calibration"], "isotonic");
  EXPECT_DOUBLE_EQ(metrics["ece"].get<double>(), with.calibration.ece);
  EXPECT_DOUBLE_EQ(metrics["ece_uncalibrated"].get<double>(), with.calibration.ece_uncalibrated);
  EXPECT_FALSE(nlohmann::json::parse(read_file(tmp_ / "plain/eval/metrics.json")).contains("ece_uncalibrated"));
  EXPECT_TRUE(file_exists(tmp_ / "iso/eval/reliability.png"));
  EXPECT_TRUE(file_exists(tmp_ / "plain/eval/reliability.png"));
  const std::string report = read_file(tmp_ / "iso/eval/report.md");
  EXPECT_NE(report.find("## Calibration"), std::string::npos);
  EXPECT_NE(report.find("fraction important before"), std::string::npos);

  // Evaluated with eval.calibration=none, the run gives the model's own scores again.
  ExperimentConfig off = calibrated;
  off.eval.calibration = "none";
  EXPECT_EQ(evaluated(off, "iso").objects.front().score, without.objects.front().score);
}

TEST_F(ScoreCalibrationFit, ResumedRunKeepsItsMapAndAMismatchIsAClearError) {
  ExperimentConfig calibrated = config_;
  calibrated.eval.calibration = "platt";
  train(calibrated, "platt");
  const std::string path = run::score_calibration_path(tmp_ / "platt");
  const std::string before = read_file(path);
  EXPECT_GT(eval::parse_calibration_json(before, path).a, 0.0);
  train(calibrated, "platt", /*resume=*/true);
  EXPECT_EQ(read_file(path), before);

  ExperimentConfig other = calibrated;
  other.eval.calibration = "isotonic";
  try {
    evaluated(other, "platt");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find("holds a platt calibration"), std::string::npos) << e.what();
  }
  // A run trained without one cannot be evaluated as calibrated.
  train(config_, "plain");
  ExperimentConfig asks = config_;
  asks.eval.calibration = "platt";
  EXPECT_THROW(evaluated(asks, "plain"), Error);
}

// An ensemble is calibrated as a whole: its members are not (their eval.calibration is none).
TEST_F(ScoreCalibrationFit, AnEnsembleCalibratesItsCombinedScore) {
  make_dirs(tmp_ / "cfg");
  atomic_write(tmp_ / "cfg/area.yaml", "model:\n  kind: heuristic\nbaseline:\n  heuristic: area\n");
  atomic_write(tmp_ / "cfg/logreg.yaml", "model:\n  kind: logreg\n");
  ExperimentConfig ensemble = config_;
  ensemble.model.kind = "ensemble";
  ensemble.model.members = {tmp_ / "cfg/area.yaml", tmp_ / "cfg/logreg.yaml"};
  ensemble.eval.calibration = "platt";
  train(ensemble, "ens");
  EXPECT_TRUE(file_exists(run::score_calibration_path(tmp_ / "ens")));
  EXPECT_FALSE(file_exists(run::score_calibration_path(tmp_ / "ens/members/2")));
  EXPECT_EQ(load_config(tmp_ / "ens/members/2/config.yaml").eval.calibration, "none");
  const EvalRunResult r = evaluated(ensemble, "ens");
  EXPECT_EQ(r.calibration.method, "platt");
  ExperimentConfig off = ensemble;
  off.eval.calibration = "none";
  EXPECT_EQ(evaluated(off, "ens").evaluation.overall.ap, r.evaluation.overall.ap);
}

TEST_F(ScoreCalibrationFit, FrameSplitFoldsAreByDriveOverEveryDrive) {
  ExperimentConfig frames = config_;
  frames.data.split = "frames";
  frames.data.test_drives.clear();
  frames.eval.calibration = "isotonic";
  train(frames, "frames");
  const std::string folds = read_file(tmp_ / "frames/calibration/folds.txt");
  for (const char* id : {"0001", "0002", "0003", "0004", "0005", "0006"})
    EXPECT_NE(folds.find(std::string(" ") + id + " "), std::string::npos) << id;
  EXPECT_TRUE(file_exists(run::score_calibration_path(tmp_ / "frames")));
  const auto cv = calibration_cv_config(frames, {"0001", "0002"});
  EXPECT_EQ(cv.eval.calibration, "none");
  EXPECT_EQ(cv.data.drives, (std::vector<std::string>{"0001", "0002"}));
}

}  // namespace
}  // namespace toi::train
