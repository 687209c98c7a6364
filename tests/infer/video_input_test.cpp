// `toi predict` on the inputs people have: a video file instead of the PNG folder, MOTChallenge
// boxes instead of TOI, and the yaw rate from a CSV or another OXTS folder. Each scores as the
// KITTI-folder path does, within what the video codec allows.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <map>

#include "core/error.h"
#include "core/fs.h"
#include "infer/frame_source.h"
#include "infer/predict.h"
#include "infer/run.h"
#include "stream_fixture.h"
#include "test_util.h"

namespace toi::infer {
namespace {

constexpr int kVideoFrames = 12;

ExperimentConfig config_for(const ::toi::test::TempDir& tmp) {
  ExperimentConfig c = test::tiny_config();
  c.prep.semantic = "png:" + (tmp / "semantic");
  return c;
}

// Writes the drive's PNG frames as a video; false when this OpenCV cannot encode `fourcc`.
bool write_video(const std::string& drive, const std::string& path, const char* fourcc) {
  cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]),
                         10.0, cv::Size(test::kWidth, test::kHeight));
  if (!writer.isOpened()) return false;
  for (int f = 0; f < kVideoFrames; ++f) writer.write(cv::imread(drive + "/image_02/data/" + test::name10(f) + ".png"));
  writer.release();
  return true;
}

// The TOI boxes of the fixture as MOTChallenge rows (1-based frames, width / height).
void write_mot(const std::string& path) {
  std::string rows;
  for (const auto& [f, list] : test::drive_boxes(kVideoFrames))
    for (const auto& b : list) {
      char line[160];
      std::snprintf(line, sizeof line, "%d,%d,%.9g,%.9g,%.9g,%.9g,1,-1,-1,-1\n", f + 1, b.track_id, b.box.x1,
                    b.box.y1, b.box.x2 - b.box.x1, b.box.y2 - b.box.y1);
      rows += line;
    }
  atomic_write(path, rows);
}

std::map<std::pair<int, int>, float> scores(const PredictSummary& s) {
  std::map<std::pair<int, int>, float> out;
  for (const auto& f : s.results)
    for (const auto& o : f.objects) out[{f.frame, o.track_id}] = o.score;
  return out;
}

double max_difference(const std::map<std::pair<int, int>, float>& a, const std::map<std::pair<int, int>, float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0;
  for (const auto& [k, v] : a) {
    auto it = b.find(k);
    if (it == b.end()) {
      ADD_FAILURE() << "frame " << k.first << " track " << k.second << " missing";
      continue;
    }
    worst = std::max(worst, std::fabs(double(v) - it->second));
  }
  return worst;
}

struct Fixture {
  ::toi::test::TempDir tmp;
  std::string drive = test::write_drive(tmp, kVideoFrames);
  LoadedModel model = load_model("", config_for(tmp));

  PredictSummary run(PredictRequest r) {
    r.progress = false;
    r.keep_results = true;
    return predict(r, model);
  }
  PredictSummary folder_run() {
    PredictRequest r;
    r.drive_dir = drive;
    r.boxes_file = tmp / "0042.txt";
    return run(r);
  }
  PredictSummary video_run(const std::string& video) {
    write_mot(tmp / "drive.mot");
    PredictRequest r;
    r.video_in = video;
    r.boxes_file = tmp / "drive.mot";
    r.boxes_format = "mot";
    r.yaw.oxts_dir = drive;  // the same E as the folder's
    return run(r);
  }
};

// PNG frames in an MP4 (fourcc MPNG; FFmpeg stores them under the mp4v tag and decodes them back
// bit-exact): lossless, so the scores equal the folder's.
TEST(VideoInput, LosslessMp4AndMotBoxesScoreAsTheFolder) {
  Fixture fx;
  const std::string video = fx.tmp / "2011_09_26_drive_0042_sync.mp4";
  ASSERT_TRUE(write_video(fx.drive, video, "MPNG")) << "OpenCV's FFmpeg cannot write PNG frames into an MP4";
  const PredictSummary folder = fx.folder_run(), from_video = fx.video_run(video);
  EXPECT_EQ(from_video.drive_id, "0042");
  EXPECT_EQ(from_video.frames, kVideoFrames);
  EXPECT_EQ(from_video.yaw_source, "oxts " + fx.drive);
  EXPECT_LE(max_difference(scores(folder), scores(from_video)), 1e-6);
  EXPECT_TRUE(from_video.jsonl.empty());  // no out_dir: results only
}

// MP4 with MPEG-4 part 2 (mp4v, what most tools write) is lossy: frames differ from the PNGs by
// the codec's error, which the scores follow. Measured 0.0057 on this drive; bound 0.02.
TEST(VideoInput, Mp4ScoresWithinTheCodecsError) {
  Fixture fx;
  const std::string video = fx.tmp / "2011_09_26_drive_0042_sync.mp4";
  ASSERT_TRUE(write_video(fx.drive, video, "mp4v"));
  const double worst = max_difference(scores(fx.folder_run()), scores(fx.video_run(video)));
  std::printf("[ mp4v ] max |score difference| to the PNG folder: %.3g\n", worst);
  RecordProperty("mp4v_max_score_difference", std::to_string(worst));
  EXPECT_LE(worst, 0.02);
}

TEST(VideoInput, YawFromCsvAndBadYawOptions) {
  Fixture fx;
  std::string csv = "frame,yaw_rate_deg_s\n";
  for (int f = 0; f < kVideoFrames; ++f) csv += std::to_string(f) + "," + std::to_string(test::drive_yaw(f)) + "\n";
  atomic_write(fx.tmp / "yaw.csv", csv);
  PredictRequest r;
  r.drive_dir = fx.drive;
  r.boxes_file = fx.tmp / "0042.txt";
  r.yaw.csv = fx.tmp / "yaw.csv";
  const PredictSummary from_csv = fx.run(r);
  EXPECT_EQ(from_csv.yaw_source, "csv " + r.yaw.csv);
  EXPECT_LE(max_difference(scores(fx.folder_run()), scores(from_csv)), 1e-6);

  auto error_of = [&](PredictRequest q) {
    try {
      fx.run(q);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PredictRequest both = r;
  both.yaw.oxts_dir = fx.drive;
  EXPECT_NE(error_of(both).find("one way"), std::string::npos);
  PredictRequest short_csv = r;
  atomic_write(fx.tmp / "short.csv", "0,1\n1,2\n");
  short_csv.yaw.csv = fx.tmp / "short.csv";
  EXPECT_NE(error_of(short_csv).find("2 yaw rates for 12 frames"), std::string::npos);
  PredictRequest no_camera = r;
  no_camera.yaw = YawRequest{};
  no_camera.yaw.focal_px = 500;
  EXPECT_NE(error_of(no_camera).find("add --yaw-from-video"), std::string::npos);
  PredictRequest two_sources = r;
  two_sources.video_in = fx.tmp / "missing.mp4";
  EXPECT_NE(error_of(two_sources).find("give the frames one way"), std::string::npos);
}

TEST(FrameSource, VideoFramesInOrderAndClearErrors) {
  Fixture fx;
  const std::string video = fx.tmp / "clip.avi";
  ASSERT_TRUE(write_video(fx.drive, video, "MPNG"));
  FrameSource s = FrameSource::open_video(video);
  EXPECT_EQ(s.drive.num_frames, kVideoFrames);
  EXPECT_EQ(s.drive.id, "clip");
  EXPECT_DOUBLE_EQ(s.fps, 10.0);
  const cv::Mat first = s.read(0);
  EXPECT_EQ(first.cols, test::kWidth);
  EXPECT_THROW(s.read(5), Error);  // out of order
  s.rewind();
  EXPECT_EQ(cv::norm(s.read(0), first, cv::NORM_INF), 0);
  EXPECT_THROW(FrameSource::open_video(fx.tmp / "none.mp4"), Error);
  atomic_write(fx.tmp / "junk.mp4", "not a video");
  EXPECT_THROW(FrameSource::open_video(fx.tmp / "junk.mp4"), Error);
}

}  // namespace
}  // namespace toi::infer
