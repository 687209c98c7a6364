// The yaw rate from the video: filling and smoothing of the per-pair measurements, and the
// estimate on a turning `toi synth` drive against the world's own OXTS.
#include "prep/ego_motion.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <map>

#include "core/error.h"
#include "core/text.h"
#include "data/parsers.h"
#include "prep/flow.h"
#include "synth/generate.h"
#include "test_util.h"

namespace toi::prep {
namespace {

YawMeasurement measured(std::optional<double> yaw) {
  YawMeasurement m;
  m.yaw_rate_deg_s = yaw;
  return m;
}

TEST(SmoothYawRates, FillsGapsCentresPairsAndAverages) {
  // frame 0 has no pair; pair 2 failed; pair 4 failed at the end. Filled: 1 1 2 3 3; pair t
  // measures t - 1/2, so frame t takes the mean of pairs t and t + 1: 1 1.5 2.5 3 3.
  const std::vector<YawMeasurement> m = {measured({}), measured(1.0), measured({}), measured(3.0), measured({})};
  EXPECT_EQ(smooth_yaw_rates(m, 1), (std::vector<double>{1.0, 1.5, 2.5, 3.0, 3.0}));
  const auto s = smooth_yaw_rates(m, 3);  // centred mean of 3 (2 at the ends)
  EXPECT_DOUBLE_EQ(s[0], 1.25);
  EXPECT_DOUBLE_EQ(s[1], 5.0 / 3);
  EXPECT_DOUBLE_EQ(s[2], 7.0 / 3);
  EXPECT_DOUBLE_EQ(s[4], 3.0);
  EXPECT_EQ(smooth_yaw_rates({measured({})}, 5), (std::vector<double>{0.0}));
  EXPECT_THROW(smooth_yaw_rates({measured({}), measured({})}, 5), Error);
}

TEST(CompareYawRates, ErrorAndIntentionClasses) {
  const auto a = compare_yaw_rates({0, 3, -3, 2}, {1, 2.5, -1, 3}, 2.2);
  EXPECT_EQ(a.frames, 4);
  EXPECT_DOUBLE_EQ(a.mean_abs_error_deg_s, (1 + 0.5 + 2 + 1) / 4.0);
  EXPECT_DOUBLE_EQ(a.intention_agreement, 0.5);  // straight=straight, left=left; right/straight, straight/left
  EXPECT_THROW(compare_yaw_rates({1}, {1, 2}, 2.2), Error);
}

TEST(IntentionClass, LeftAboveBetaRightBelowMinusBeta) {
  EXPECT_EQ(intention_class(2.3, 2.2), 1);
  EXPECT_EQ(intention_class(2.2, 2.2), 0);  // the threshold itself is straight, both sides
  EXPECT_EQ(intention_class(-2.2, 2.2), 0);
  EXPECT_EQ(intention_class(-2.3, 2.2), -1);
  EXPECT_EQ(intention_class(0.0, 2.2), 0);
}

TEST(YawFromVideo, RefusesBadCameraAndFrames) {
  EXPECT_THROW(YawFromVideo({0, 0, 10, 10}, 10, {}), Error);
  EXPECT_THROW(YawFromVideo({700, 700, 600, 170}, 0, {}), Error);
  YawFromVideo y({700, 700, 80, 48}, 10, {});
  EXPECT_FALSE(y.push(cv::Mat(96, 160, CV_8UC3, cv::Scalar(9, 9, 9)), {}).yaw_rate_deg_s);  // first frame
  EXPECT_THROW(y.push(cv::Mat(96, 160, CV_8UC1), {}), Error);
  EXPECT_THROW(y.push(cv::Mat(90, 160, CV_8UC3, cv::Scalar(9, 9, 9)), {}), Error);
}

// A textured frame shifted by a known amount: the background map is that shift; a moving object
// masked by its box does not pull the estimate; a featureless frame gives no estimate.
TEST(BackgroundMotion, RecoversAKnownShiftAndIgnoresMaskedObjects) {
  cv::Mat texture(240, 400, CV_8UC3);
  cv::randu(texture, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(texture, texture, cv::Size(5, 5), 1.5);
  const cv::Matx23d shift(1, 0, 6.0, 0, 1, -3.0);
  cv::Mat moved;
  cv::warpAffine(texture, moved, cv::Mat(shift), texture.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  const data::Box object{150, 80, 230, 160};
  moved(cv::Rect(150, 80, 80, 80)).setTo(cv::Scalar(200, 30, 30));  // something moving on its own
  BackgroundMotion estimate({});
  EXPECT_FALSE(estimate.push(texture, {object}));  // the first frame
  const auto m = estimate.push(moved, {object});
  ASSERT_TRUE(m);
  EXPECT_NEAR((*m)(0, 2), 6.0, 0.2);
  EXPECT_NEAR((*m)(1, 2), -3.0, 0.2);
  EXPECT_NEAR((*m)(0, 0), 1.0, 0.01);
  EXPECT_NEAR((*m)(0, 1), 0.0, 0.01);
  BackgroundMotion flat({});
  flat.push(cv::Mat(240, 400, CV_8UC3, cv::Scalar(9, 9, 9)), {});
  EXPECT_FALSE(flat.push(cv::Mat(240, 400, CV_8UC3, cv::Scalar(9, 9, 9)), {}));
  EXPECT_THROW(flat.push(cv::Mat(240, 400, CV_8UC1), {}), Error);
}

// One generated drive: its frames' yaw from the video (objects masked by their annotated boxes)
// against the world's OXTS.
struct DriveYaw {
  YawAgreement agreement;
  int estimated = 0, pairs = 0, left_frames = 0, right_frames = 0;
};

DriveYaw yaw_of_synth_drive(int seed, int frames) {
  test::TempDir dir;
  synth::SynthConfig config;
  config.drives = 1;
  config.frames = frames;
  config.seed = seed;
  config.semantic = false;
  config.lanes = false;
  config.png_compression = 0;
  synth::GenerateOptions options;
  options.progress = false;
  const auto stats = synth::generate(config, dir.str(), options);
  const std::string drive = dir.str() + "/raw/2011_09_26/2011_09_26_drive_0001_sync";
  const std::string calib = dir.str() + "/raw/2011_09_26/calib_cam_to_cam.txt";
  const std::string ann = dir.str() + "/annotations/toi/0001.txt";
  std::map<int, std::vector<data::Box>> boxes;
  for (const auto& r : data::parse_toi(read_file(ann), ann)) boxes[r.frame].push_back(r.box);
  std::vector<double> truth;
  for (const auto& r : data::read_oxts_folder(drive)) truth.push_back(r.yaw_rate_deg_s());

  const EgoMotionConfig ego;
  YawFromVideo estimator(data::parse_kitti_calibration(read_file(calib), calib), 10.0, ego);
  std::vector<YawMeasurement> pairs;
  DriveYaw out;
  for (int f = 0; f < frames; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "/image_02/data/%010d.png", f);
    pairs.push_back(estimator.push(read_rgb(drive + name), boxes[f]));
    out.estimated += pairs.back().yaw_rate_deg_s.has_value();
  }
  out.pairs = frames - 1;
  out.agreement = compare_yaw_rates(smooth_yaw_rates(pairs, ego.smooth_frames), truth, 2.2);
  out.left_frames = stats.per_drive.at(0).longest_left_turn;
  out.right_frames = stats.per_drive.at(0).longest_right_turn;
  return out;
}

// Issue 17 acceptance: on generated drives with a left turn (seed 8) and a right turn (seed 6),
// neither used to choose prep.ego's defaults (seed 5 was), the estimate from the frames alone
// follows the world's OXTS yaw rate and gives the same intention class on nearly every frame.
TEST(YawFromVideo, FollowsTheOxtsOfTurningSynthDrives) {
  for (const auto& [seed, turn] : {std::pair<int, const char*>{8, "left"}, {6, "right"}}) {
    const DriveYaw d = yaw_of_synth_drive(seed, 200);
    const std::string figures = std::string(turn) + " turn (seed " + std::to_string(seed) + "): mean |error| " +
                                std::to_string(d.agreement.mean_abs_error_deg_s) + " deg/s, intention " +
                                std::to_string(d.agreement.intention_agreement) + ", " + std::to_string(d.estimated) +
                                " of " + std::to_string(d.pairs) + " pairs estimated; longest turns " +
                                std::to_string(d.left_frames) + " left / " + std::to_string(d.right_frames) +
                                " right frames";
    std::printf("[ yaw from video ] %s\n", figures.c_str());
    RecordProperty(std::string("yaw_mae_deg_s_") + turn, std::to_string(d.agreement.mean_abs_error_deg_s));
    RecordProperty(std::string("yaw_intention_agreement_") + turn, std::to_string(d.agreement.intention_agreement));
    ASSERT_GE(std::string(turn) == "left" ? d.left_frames : d.right_frames, 16) << "the drive must turn " << turn;
    EXPECT_GE(d.estimated, d.pairs * 8 / 10) << figures;
    EXPECT_LE(d.agreement.mean_abs_error_deg_s, 1.0) << figures;
    EXPECT_GE(d.agreement.intention_agreement, 0.95) << figures;
  }
}

}  // namespace
}  // namespace toi::prep
