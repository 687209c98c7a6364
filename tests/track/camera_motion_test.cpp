// track/camera_motion.h: what the camera's motion does to a track's Kalman state, and the image
// shift of the ego car's turn.
#include "track/camera_motion.h"

#include "track/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

namespace toi::track {
namespace {

TEST(CameraMotion, TranslationMovesTheBoxAndKeepsItsVelocityAndSize) {
  KalmanState s = kalman_initiate({100, 50, 140, 130});  // centre (120, 90), h 80
  s.mean[4] = 2, s.mean[5] = -1;
  const KalmanState before = s;
  CameraMotion shift;
  shift.tx = 12.5, shift.ty = -3;
  warp_state(s, shift);
  EXPECT_DOUBLE_EQ(s.mean[0], 132.5);
  EXPECT_DOUBLE_EQ(s.mean[1], 87);
  EXPECT_DOUBLE_EQ(s.mean[3], 80);
  EXPECT_DOUBLE_EQ(s.mean[4], 2);
  EXPECT_DOUBLE_EQ(s.mean[5], -1);
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) EXPECT_DOUBLE_EQ(s.covariance[i][j], before.covariance[i][j]) << i << " " << j;
  KalmanState same = before;
  warp_state(same, CameraMotion{});
  EXPECT_EQ(same.mean, before.mean);
}

TEST(CameraMotion, RotationAndZoomTurnTheVelocityAndScaleTheHeight) {
  KalmanState s = kalman_initiate({0, 0, 20, 40});  // centre (10, 20), h 40
  s.mean[4] = 1, s.mean[5] = 0;
  const double c = std::cos(0.1) * 1.1, n = std::sin(0.1) * 1.1;  // 0.1 rad, zoom 1.1
  const CameraMotion m{c, -n, 5, n, c, 0};
  const double p00 = s.covariance[0][0], p33 = s.covariance[3][3];
  warp_state(s, m);
  EXPECT_NEAR(s.mean[0], c * 10 - n * 20 + 5, 1e-12);
  EXPECT_NEAR(s.mean[1], n * 10 + c * 20, 1e-12);
  EXPECT_NEAR(s.mean[3], 44, 1e-9);
  EXPECT_NEAR(s.mean[4], c, 1e-12);
  EXPECT_NEAR(s.mean[5], n, 1e-12);
  EXPECT_NEAR(s.covariance[3][3], p33 * 1.21, 1e-9);
  EXPECT_NEAR(s.covariance[0][0] + s.covariance[1][1], 2 * p00 * 1.21, 1e-9);  // isotropic, scaled
}

TEST(CameraMotion, ATurnToTheLeftMovesTheSceneRight) {
  const CameraMotion m = yaw_motion(10, 10, 721);  // 10 deg/s for 0.1 s through KITTI's lens
  EXPECT_NEAR(m.tx, 721 * std::tan(1.0 * 3.14159265358979 / 180), 1e-9);
  EXPECT_GT(m.tx, 12.5);
  EXPECT_LT(yaw_motion(-10, 10, 721).tx, 0);
  EXPECT_TRUE(yaw_motion(10, 0, 721).identity());
  EXPECT_TRUE(yaw_motion(0, 10, 721).identity());
}

// A pan: a still object drifts 30 px a frame across the image while the camera turns, by more
// than its 40 px box can overlap. Compensated, the tracker keeps one id; not compensated, the
// jump (the filter's velocity starts at 0) breaks the track.
TEST(CameraMotion, CompensatedPanKeepsOneIdWhereTheRawTrackerBreaks) {
  TrackConfig config;
  config.min_hits = 1;
  std::vector<data::Detection> dets;
  std::vector<CameraMotion> motions;
  for (int f = 0; f < 12; ++f) {
    const float x = 100.0f + 30.0f * f;
    dets.push_back({f, data::Box{x, 100, x + 40, 180}, 0.9, "car"});
    CameraMotion m;
    m.tx = f == 0 ? 0 : 30;
    motions.push_back(m);
  }
  auto ids = [](const std::vector<data::MotRow>& rows) {
    std::set<int> out;
    for (const auto& r : rows) out.insert(r.track_id);
    return out;
  };
  const auto compensated = track_detections(dets, config, motions);
  EXPECT_EQ(compensated.size(), 12u);
  EXPECT_EQ(ids(compensated).size(), 1u);
  EXPECT_GT(ids(track_detections(dets, config)).size(), 1u);
}

}  // namespace
}  // namespace toi::track
