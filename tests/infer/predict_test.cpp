// `toi predict` end to end on a small drive folder: tables, PNG, MP4; a saved run loads back to
// the same scores; and the bad inputs of the issue are clear errors that write nothing.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/parsers.h"
#include "eval/report.h"
#include "eval/score_calibration.h"
#include "eval/smoothing.h"
#include "infer/draw.h"
#include "infer/predict.h"
#include "infer/run.h"
#include "model/weights.h"
#include "stream_fixture.h"
#include "test_util.h"
#include "train/trainer.h"

namespace toi::infer {
namespace {
namespace fs = std::filesystem;

constexpr int kPredictFrames = 12;

ExperimentConfig predict_config(const ::toi::test::TempDir& tmp) {
  ExperimentConfig c = test::tiny_config();
  c.prep.semantic = "png:" + (tmp / "semantic");
  return c;
}

PredictRequest request(const ::toi::test::TempDir& tmp, const std::string& drive) {
  PredictRequest r;
  r.drive_dir = drive;
  r.boxes_file = tmp / "0042.txt";
  r.out_dir = tmp / "out";
  r.progress = false;
  return r;
}

TEST(Predict, WritesTablesPngAndVideo) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, kPredictFrames);
  PredictRequest req = request(tmp, drive);
  req.video_out = tmp / "video/drive.mp4";
  const auto s = run_predict("", predict_config(tmp), {}, req);
  EXPECT_EQ(s.frames, kPredictFrames);
  EXPECT_TRUE(s.has_oxts);
  int64_t boxes = 0;
  for (const auto& [f, list] : test::drive_boxes(kPredictFrames)) boxes += static_cast<int64_t>(list.size());
  EXPECT_EQ(s.rows, boxes);  // clamp policy: every box scored

  const std::string jsonl = read_file(s.jsonl);  // split_lines returns views into it
  const auto lines = split_lines(jsonl);
  ASSERT_EQ(static_cast<int64_t>(lines.size()), boxes);
  int previous_frame = -1;
  for (const auto& line : lines) {
    const auto j = nlohmann::json::parse(line.text);
    EXPECT_GE(j["frame"].get<int>(), previous_frame);
    previous_frame = j["frame"].get<int>();
    const double score = j["score"].get<double>();
    EXPECT_GE(score, 0.0);
    EXPECT_LE(score, 1.0);
    EXPECT_EQ(j["important"].get<bool>(), score >= 0.5);
    EXPECT_FALSE(j["gate_p"].is_null());
    const std::string intention = j["intention"];
    const double e = j["yaw_rate_deg_s"].get<double>();
    EXPECT_EQ(intention, e > 2.2 ? "left" : e < -2.2 ? "right" : "straight");
  }
  const std::string csv = read_file(s.csv);
  EXPECT_EQ(static_cast<int64_t>(split_lines(csv).size()), boxes + 1);
  const cv::Mat png = cv::imread(s.png);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, test::kWidth);
  EXPECT_EQ(png.rows, test::kHeight);
  EXPECT_EQ(s.video_frames, kPredictFrames);
  EXPECT_EQ(count_video_frames(req.video_out), kPredictFrames);
  EXPECT_TRUE(file_exists(tmp / "out/config.yaml"));
}

TEST(Predict, SavedRunLoadsBackToTheSameScores) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, 6);
  ExperimentConfig config = predict_config(tmp);
  config.train.seed = 11;
  LoadedModel random = load_model("", config);
  // A run folder as `toi train` leaves it: config.yaml + checkpoint.pt.
  make_dirs(tmp / "run");
  atomic_write(tmp / "run/config.yaml", to_yaml(config));
  model::save_checkpoint(tmp / "run/checkpoint.pt", *random.net, to_yaml(config));
  PredictRequest req = request(tmp, drive);
  const auto a = predict(req, random);
  const std::string first = read_file(a.csv);
  config.train.seed = 12;  // another seed: other random weights unless the checkpoint is loaded
  const auto b = run_predict(tmp / "run", config, {}, req);
  EXPECT_EQ(read_file(b.csv), first);
  // A checkpoint of another model shape is refused, naming the run's file.
  atomic_write(tmp / "run/config.yaml", to_yaml(config));
  EXPECT_THROW(run_predict(tmp / "run", config, {"model.hidden=32"}, req), Error);
  EXPECT_THROW(run_predict(tmp / "nothing", config, {}, req), Error);
}

// The bad inputs of the issue: each a toi::Error, and no output written.
void expect_error_and_no_output(const ::toi::test::TempDir& tmp, const PredictRequest& req, const ExperimentConfig& c,
                                const std::string& expected) {
  try {
    run_predict("", c, {}, req);
    ADD_FAILURE() << "expected toi::Error containing '" << expected << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
  EXPECT_FALSE(file_exists(tmp / "out/predictions.jsonl"));
  EXPECT_FALSE(file_exists(tmp / "out/predictions.csv"));
  if (!req.video_out.empty()) {
    EXPECT_FALSE(file_exists(req.video_out));
  }
}

TEST(PredictBadInputs, BoxesFileOfAnotherDrive) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, 6);
  PredictRequest req = request(tmp, drive);
  // Longer drive: boxes beyond frame 5.
  atomic_write(tmp / "0042.txt", "0 1 10 10 20 20 1\n40 1 10 10 20 20 1\n");
  expect_error_and_no_output(tmp, req, predict_config(tmp), "has boxes at frame 40 but the drive has 6 frames");
  // A TOI file named after another drive.
  atomic_write(tmp / "0009.txt", "0 1 10 10 20 20 1\n");
  req.boxes_file = tmp / "0009.txt";
  expect_error_and_no_output(tmp, req, predict_config(tmp), "annotation of drive 0009 but the frames are drive 0042");
}

TEST(PredictBadInputs, FramesMissingInTheMiddle) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, 8);
  fs::remove(drive + "/image_02/data/" + test::name10(4) + ".png");
  expect_error_and_no_output(tmp, request(tmp, drive), predict_config(tmp), "0000000004.png is missing (found 0..3, 5..7)");
}

TEST(PredictBadInputs, CorruptPng) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, 8);
  const std::string bad = drive + "/image_02/data/" + test::name10(5) + ".png";
  const std::string bytes = read_file(bad);
  atomic_write(bad, bytes.substr(0, bytes.size() / 3));  // truncated PNG
  PredictRequest req = request(tmp, drive);
  req.video_out = tmp / "v.mp4";
  expect_error_and_no_output(tmp, req, predict_config(tmp), bad);
}

TEST(PredictBadInputs, TrackIdReused) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, 6);
  atomic_write(tmp / "0042.txt", "0 1 10 10 20 20 1\n2 3 10 10 20 20 1\n2 3 50 10 70 20 0\n");
  expect_error_and_no_output(tmp, request(tmp, drive), predict_config(tmp), "frame 2");
}

TEST(PredictBadInputs, SemanticModelWithoutSemanticSource) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, 4);
  ExperimentConfig c = test::tiny_config();  // prep.semantic = none
  expect_error_and_no_output(tmp, request(tmp, drive), c, "prep.semantic");
  c.model.use_semantics = false;  // then no G is needed
  EXPECT_NO_THROW(run_predict("", c, {}, request(tmp, drive)));
}

}  // namespace
}  // namespace toi::infer

namespace toi::infer {
namespace {

// Trains `config` into TMP/run on the annotations in TMP/ann.
void train_on_own_boxes(const ExperimentConfig& config, const ::toi::test::TempDir& tmp) {
  train::TrainRequest t;
  t.sources.annotations_dir = tmp / "ann";
  t.run_dir = tmp / "run";
  train::TrainHooks hooks;
  hooks.progress = false;
  train::run_training(config, t, hooks);
}

// The area heuristic trained by `toi train` on the drive's own boxes (tmp/run): its config.
ExperimentConfig area_heuristic_run(const ::toi::test::TempDir& tmp) {
  make_dirs(tmp / "ann");
  atomic_write(tmp / "ann/0042.txt", read_file(tmp / "0042.txt"));
  ExperimentConfig c = predict_config(tmp);
  c.model.kind = "heuristic";
  c.baseline.heuristic = "area";
  c.data.split = "frames";
  train_on_own_boxes(c, tmp);
  return c;
}

// A box-level baseline run (model.kind = heuristic, trained by `toi train` on the drive's own
// boxes) predicts the drive through the same command: one row per box, the area heuristic's
// order (a larger box of a frame scores higher), and the PNG and tables written.
TEST(Predict, BoxBaselineRunScoresEveryBox) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, kPredictFrames);
  const ExperimentConfig c = area_heuristic_run(tmp);

  const auto s = run_predict(tmp / "run", c, {}, request(tmp, drive));
  int64_t boxes = 0;
  for (const auto& [f, list] : test::drive_boxes(kPredictFrames)) boxes += static_cast<int64_t>(list.size());
  EXPECT_EQ(s.rows, boxes);
  EXPECT_TRUE(fs::exists(s.png));
  std::map<int, std::vector<std::pair<double, double>>> by_frame;  // frame -> (area, score)
  const std::string jsonl = read_file(s.jsonl);
  for (const auto& line : split_lines(jsonl)) {
    const auto j = nlohmann::json::parse(line.text);
    const auto& b = j["box"];
    const double area = (b[2].get<double>() - b[0].get<double>()) * (b[3].get<double>() - b[1].get<double>());
    by_frame[j["frame"].get<int>()].push_back({area, j["score"].get<double>()});
  }
  for (auto& [f, v] : by_frame) {
    std::sort(v.begin(), v.end());
    for (size_t i = 1; i < v.size(); ++i) {
      if (v[i].first > v[i - 1].first) {
        EXPECT_GT(v[i].second, v[i - 1].second) << "frame " << f;
      }
    }
  }
  // A baseline of another kind than the run's is refused.
  ExperimentConfig other = c;
  EXPECT_THROW(run_predict(tmp / "run", other, {"model.kind=xgboost"}, request(tmp, drive)), Error);
}

// eval.calibration: a clip-scored run's predictions are mapped by RUN/score_calibration.json,
// which load_model opens once (here written by hand over a run trained without one).
TEST(Predict, CalibratedBoxBaselineRunMapsEveryScore) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, kPredictFrames);
  const ExperimentConfig c = area_heuristic_run(tmp);
  const auto scores = [&](const std::vector<std::string>& overrides) {
    PredictRequest r = request(tmp, drive);
    r.keep_results = true;
    std::vector<double> out;
    for (const auto& f : run_predict(tmp / "run", c, overrides, r).results)
      for (const auto& o : f.objects) out.push_back(o.score);
    return out;
  };
  const auto plain = scores({});
  EXPECT_THROW(scores({"eval.calibration=platt"}), Error);  // no file yet
  eval::ScoreCalibration map;
  map.method = "platt";
  map.a = 0.5;
  map.b = -1.0;
  atomic_write(tmp / "run/score_calibration.json", eval::calibration_json(map));
  EXPECT_EQ(load_model(tmp / "run", c, {"eval.calibration=platt"}).calibration->method, "platt");
  const auto mapped = scores({"eval.calibration=platt"});
  ASSERT_EQ(mapped.size(), plain.size());
  ASSERT_FALSE(plain.empty());
  for (size_t i = 0; i < plain.size(); ++i) EXPECT_NEAR(mapped[i], map.apply(plain[i]), 1e-6) << i;
  EXPECT_EQ(scores({}), plain);  // the run's own config (eval.calibration none) reads no file
}

// An ensemble run (model.kind = ensemble of the area heuristic and logistic regression, smoothed
// over each track's past) predicts through the same command; its scores are the smoothed mean of
// what each member's own run folder predicts.
TEST(Predict, EnsembleRunScoresTheSmoothedMeanOfItsMembers) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, kPredictFrames);
  make_dirs(tmp / "ann");
  make_dirs(tmp / "cfg");
  atomic_write(tmp / "ann/0042.txt", read_file(tmp / "0042.txt"));
  atomic_write(tmp / "cfg/area.yaml", "model:\n  kind: heuristic\nbaseline:\n  heuristic: area\n");
  atomic_write(tmp / "cfg/logreg.yaml", "model:\n  kind: logreg\n");
  ExperimentConfig c = predict_config(tmp);
  c.model.kind = "ensemble";
  c.model.members = {tmp / "cfg/area.yaml", tmp / "cfg/logreg.yaml"};
  c.model.smooth = 0.5;
  c.data.split = "frames";
  train_on_own_boxes(c, tmp);

  std::map<std::pair<int, int>, double> members;  // (frame, track) -> sum of member scores
  for (const char* m : {"run/members/1", "run/members/2"}) {
    auto req = request(tmp, drive);
    req.out_dir.clear();
    req.keep_results = true;
    for (const auto& r : run_predict(tmp / m, c, {}, req).results)
      for (const auto& o : r.objects) members[{r.frame, o.track_id}] += o.score;
  }
  auto req = request(tmp, drive);
  req.keep_results = true;
  const auto s = run_predict(tmp / "run", c, {}, req);
  eval::TrackScoreSmoother smoother(0.5);
  size_t seen = 0;
  for (const auto& r : s.results)
    for (const auto& o : r.objects) {
      const double mean = members.at({r.frame, o.track_id}) / 2;
      EXPECT_NEAR(o.score, smoother.update("0042", o.track_id, r.frame, mean), 1e-6) << r.frame;
      ++seen;
    }
  EXPECT_EQ(seen, members.size());
  EXPECT_TRUE(fs::exists(s.png));
}

}  // namespace
}  // namespace toi::infer

namespace toi::infer {
namespace {

// The drive's own boxes as detections without ids (MOT det.txt, score 0.9): `toi predict
// --detections` tracks them, scores the tracks, writes OUT/tracks.txt, and --truth matches the
// scores back to the TOI file by box.
TEST(Predict, DetectionsAreTrackedScoredAndMatchedToTheTruth) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, kPredictFrames);
  std::vector<data::Detection> dets;
  for (const auto& [f, list] : test::drive_boxes(kPredictFrames))
    for (const auto& b : list)
      if (!b.box.degenerate()) dets.push_back({f, b.box, 0.9, ""});
  atomic_write(tmp / "det.txt", data::mot_detection_rows(dets));
  PredictRequest req = request(tmp, drive);
  req.boxes_file.clear();
  req.detections_file = tmp / "det.txt";
  req.truth_file = tmp / "0042.txt";
  ExperimentConfig c = predict_config(tmp);
  c.track.min_hits = 1;  // every detection is a true box here: report tracks from their first frame
  const auto s = run_predict("", c, {}, req);
  ASSERT_FALSE(s.tracks.empty());
  const auto tracks = data::parse_mot(read_file(s.tracks), s.tracks);
  EXPECT_EQ(tracks.size(), dets.size());  // every detection ends up in a reported track
  EXPECT_GE(s.tracks_made, 3);
  EXPECT_EQ(s.rows, static_cast<int64_t>(dets.size()));
  EXPECT_GE(s.truth_ap, 0.0);
  EXPECT_EQ(s.truth_false_alarms, 0);  // every tracked box is on a true one
  const auto scored = eval::parse_scores_csv(read_file(s.truth_csv), s.truth_csv);
  EXPECT_EQ(scored.size(), data::parse_toi(read_file(tmp / "0042.txt"), "0042.txt").size());

  // With the yaw rate's camera motion (track.camera_motion=yaw) the tracker reads the drive's
  // OXTS, and importance is scored with the same rates (resolved once): the same rows, the same
  // yaw source.
  ExperimentConfig with_yaw = c;
  with_yaw.track.camera_motion = "yaw";
  fs::remove_all(tmp / "out");
  const auto y = run_predict("", with_yaw, {}, req);
  EXPECT_EQ(y.rows, s.rows);
  EXPECT_EQ(y.yaw_source, s.yaw_source);
  EXPECT_TRUE(y.has_oxts);

  // One way to give the boxes: both is an error, before anything is written.
  req.boxes_file = tmp / "0042.txt";
  fs::remove_all(tmp / "out");
  EXPECT_THROW(run_predict("", c, {}, req), Error);
  EXPECT_FALSE(fs::exists(tmp / "out"));
}

}  // namespace
}  // namespace toi::infer

namespace toi::infer {
namespace {

// --detector: an ONNX detector (the tiny YOLOv8-layout fixture of tests/detect, whose output is
// the same constant set of boxes at every frame) runs over the frames first; its boxes are kept
// as OUT/detections.txt, tracked (the same boxes every frame: one id each) and scored.
TEST(Predict, DetectorRunsOverTheFramesThenTracksAndScores) {
  ::toi::test::TempDir tmp;
  const std::string drive = test::write_drive(tmp, kPredictFrames);
  PredictRequest req = request(tmp, drive);
  req.boxes_file.clear();
  req.detector_model = std::string(TOI_SOURCE_DIR) + "/tests/detect/fixtures/yolov8_tiny.onnx";
  ExperimentConfig c = predict_config(tmp);
  c.detect.score_threshold = 0.1;
  c.detect.layout = "yolov8";  // the fixture's 10 candidates fit no real export's count: auto refuses them
  const auto s = run_predict("", c, {}, req);
  ASSERT_FALSE(s.detections.empty());
  const auto dets = data::parse_mot_detections(read_file(s.detections), s.detections);
  ASSERT_FALSE(dets.empty());
  EXPECT_EQ(dets.back().frame, kPredictFrames - 1);  // every frame went through the detector
  const auto tracks = data::parse_mot(read_file(s.tracks), s.tracks);
  ASSERT_FALSE(tracks.empty());
  std::set<int> ids;
  for (const auto& t : tracks) ids.insert(t.track_id);
  // Constant boxes: one track for each box that may start one (score >= track.new_track_score;
  // lower ones only extend tracks).
  size_t births = 0;
  for (const auto& d : dets) births += d.frame == 0 && d.score >= c.track.new_track_score;
  EXPECT_GT(births, 0u);
  EXPECT_EQ(ids.size(), births);
  EXPECT_EQ(s.rows, static_cast<int64_t>(tracks.size()));
}

}  // namespace
}  // namespace toi::infer
