// `toi train` and `toi predict` on a full disk (a small tmpfs, mounted by the test; GTEST_SKIP
// where mounting is not permitted): a toi::Error naming the path and "No space left on device",
// no temporary left, every output present is whole (the last checkpoint loads; tables are the
// complete ones), and the next run with space (the tmpfs grown in place) resumes or completes
// to the same result as a run that never ran out of space.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <string>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "fault_util.h"
#include "infer/draw.h"
#include "infer/predict.h"
#include "infer/run.h"
#include "infer/stream_fixture.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "test_util.h"
#include "train/train_fixtures.h"
#include "train/trainer.h"

namespace toi {
namespace {

constexpr size_t kPage = 4096;
size_t pages(size_t bytes) { return (bytes + kPage - 1) / kPage; }

TEST(FaultFullDisk, TrainOnAFullDiskKeepsTheLastCheckpointAndResumesToTheSameResult) {
  test::TempDir tmp;
  test::write_toi_annotations(tmp / "ann", 2, 10);
  const ExperimentConfig config = test::tiny_image_free_config();  // checkpoints every 2 steps
  train::TrainHooks hooks;
  hooks.progress = false;
  hooks.handle_signals = false;
  train::TrainRequest whole{{tmp / "ann", "", ""}, tmp / "whole", false};
  train::run_training(config, whole, hooks);
  const size_t checkpoint_bytes = read_file(tmp / "whole/checkpoint.pt").size();
  ASSERT_GT(pages(checkpoint_bytes), 4u);

  // Room for the small files and one checkpoint, not for the second one beside it (atomic
  // writes hold the previous file until the new one is whole).
  test::SmallTmpfs disk((4 + pages(checkpoint_bytes) * 3 / 2) * kPage);
  if (!disk.ok()) GTEST_SKIP() << disk.reason();
  const std::string run = disk / "run";
  std::string message;
  try {
    train::run_training(config, {{tmp / "ann", "", ""}, run, false}, hooks);
  } catch (const Error& e) {
    message = e.what();
  }
  ASSERT_FALSE(message.empty()) << "training fitted on the small disk";
  EXPECT_NE(message.find(run + "/checkpoint.pt"), std::string::npos) << message;
  EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  EXPECT_TRUE(test::leftover_temporaries(run).empty());
  model::ImportanceNet previous(config.model);
  const auto contents = model::load_checkpoint(run + "/checkpoint.pt", *previous);  // still whole
  EXPECT_FALSE(contents.training_state.empty());

  disk.resize(64 << 20);
  train::run_training(config, {{tmp / "ann", "", ""}, run, true}, hooks);
  EXPECT_LE(test::checkpoint_max_abs_diff(tmp / "whole/checkpoint.pt", run + "/checkpoint.pt", config.model), 1e-6);
  EXPECT_EQ(test::metrics_without_time(tmp / "whole"), test::metrics_without_time(run));
}

struct PredictSetup {
  test::TempDir tmp;
  std::string drive;
  infer::LoadedModel model;
  PredictSetup() {
    drive = infer::test::write_drive(tmp, 8);
    ExperimentConfig config = infer::test::tiny_config();
    config.prep.semantic = "png:" + (tmp / "semantic");
    config.train.threads = 1;
    model = infer::load_model("", config);
  }
  infer::PredictRequest request(const std::string& out, const std::string& video = "") const {
    infer::PredictRequest r;
    r.drive_dir = drive;
    r.boxes_file = tmp / "0042.txt";
    r.out_dir = out;
    r.video_out = video;
    r.progress = false;
    return r;
  }
};

TEST(FaultFullDisk, PredictOnAFullDiskNamesThePathLeavesWholeTablesAndTheNextRunCompletes) {
  PredictSetup s;
  const auto reference = infer::predict(s.request(s.tmp / "reference"), s.model);
  const size_t tables = pages(read_file(reference.jsonl).size()) + pages(read_file(reference.csv).size());
  ASSERT_GT(pages(read_file(reference.png).size()), 1u);
  test::SmallTmpfs disk((tables + 1) * kPage);  // the tables fit, the annotated PNG does not
  if (!disk.ok()) GTEST_SKIP() << disk.reason();
  const std::string out = disk / "out";
  std::string message;
  try {
    infer::predict(s.request(out), s.model);
  } catch (const Error& e) {
    message = e.what();
  }
  ASSERT_FALSE(message.empty()) << "predict fitted on the small disk";
  EXPECT_NE(message.find(out + "/frame_"), std::string::npos) << message;
  EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  EXPECT_TRUE(test::leftover_temporaries(out).empty());
  for (const auto& f : test::list_files(out))  // what is there is whole
    EXPECT_EQ(read_file(out + "/" + f), read_file(s.tmp / ("reference/" + f))) << f;

  disk.resize(16 << 20);
  const auto again = infer::predict(s.request(out), s.model);
  EXPECT_EQ(test::list_files(out), test::list_files(s.tmp / "reference"));
  for (const auto& f : test::list_files(out))
    EXPECT_EQ(read_file(out + "/" + f), read_file(s.tmp / ("reference/" + f))) << f;
  EXPECT_EQ(again.rows, reference.rows);
}

// The annotated video is written frame by frame while predicting: on a full disk the run fails
// naming the video, and neither a truncated video nor its temporary is left.
TEST(FaultFullDisk, PredictVideoOnAFullDiskLeavesNoVideo) {
  PredictSetup s;
  try {
    infer::predict(s.request(s.tmp / "reference", s.tmp / "reference.mp4"), s.model);
  } catch (const Error& e) {
    if (std::string(e.what()).find("cannot open an MP4") != std::string::npos) GTEST_SKIP() << e.what();
    throw;
  }
  const size_t video_bytes = read_file(s.tmp / "reference.mp4").size();
  ASSERT_GT(pages(video_bytes), 2u);
  test::SmallTmpfs disk(pages(video_bytes) / 2 * kPage);
  if (!disk.ok()) GTEST_SKIP() << disk.reason();
  const std::string video = disk / "drive.mp4";
  std::string message;
  try {
    infer::predict(s.request(s.tmp / "out", video), s.model);
  } catch (const Error& e) {
    message = e.what();
  }
  ASSERT_FALSE(message.empty()) << "a video that cannot fit was reported as written";
  EXPECT_NE(message.find(video), std::string::npos) << message;
  EXPECT_TRUE(test::list_files(disk.str()).empty()) << test::list_files(disk.str()).front();
  disk.resize(16 << 20);
  const auto again = infer::predict(s.request(s.tmp / "out", video), s.model);
  EXPECT_EQ(again.video_frames, 8);
}

}  // namespace
}  // namespace toi
