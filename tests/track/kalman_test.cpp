#include "track/kalman.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace toi::track {
namespace {

data::Box box_at(double cx, double cy, double w, double h) {
  return data::Box{static_cast<float>(cx - w / 2), static_cast<float>(cy - h / 2), static_cast<float>(cx + w / 2),
                   static_cast<float>(cy + h / 2)};
}

TEST(Kalman, MeasurementRoundTrip) {
  const data::Box b{10, 20, 50, 100};
  const Vec4 z = box_to_measurement(b);
  EXPECT_DOUBLE_EQ(z[0], 30);
  EXPECT_DOUBLE_EQ(z[1], 60);
  EXPECT_DOUBLE_EQ(z[2], 0.5);
  EXPECT_DOUBLE_EQ(z[3], 80);
  const data::Box back = measurement_to_box(z);
  EXPECT_FLOAT_EQ(back.x1, 10);
  EXPECT_FLOAT_EQ(back.y2, 100);
}

TEST(Kalman, LearnsAConstantVelocityAndPredictsTheNextBox) {
  // A box moving 4 px right and 1 px down a frame, growing 0.5 px in height a frame.
  auto truth = [](int f) { return box_at(100 + 4.0 * f, 200 + 1.0 * f, 0.5 * (50 + 0.5 * f), 50 + 0.5 * f); };
  KalmanState s = kalman_initiate(truth(0));
  for (int f = 1; f <= 30; ++f) {
    kalman_predict(s);
    kalman_update(s, truth(f));
  }
  EXPECT_NEAR(s.mean[4], 4.0, 0.05);  // vcx
  EXPECT_NEAR(s.mean[5], 1.0, 0.05);  // vcy
  EXPECT_NEAR(s.mean[7], 0.5, 0.05);  // vh
  // Five frames without a measurement: the prediction follows the motion.
  for (int f = 31; f <= 35; ++f) kalman_predict(s);
  const data::Box predicted = state_box(s), expected = truth(35);
  EXPECT_NEAR(predicted.x1, expected.x1, 1.0);
  EXPECT_NEAR(predicted.y1, expected.y1, 1.0);
  EXPECT_NEAR(predicted.x2, expected.x2, 1.0);
  EXPECT_NEAR(predicted.y2, expected.y2, 1.0);
}

TEST(Kalman, PredictionWidensAndUpdateNarrowsTheUncertainty) {
  KalmanState s = kalman_initiate(box_at(0, 0, 20, 40));
  const double p0 = s.covariance[0][0];
  kalman_predict(s);
  const double p1 = s.covariance[0][0];
  EXPECT_GT(p1, p0);
  kalman_update(s, box_at(1, 0, 20, 40));
  EXPECT_LT(s.covariance[0][0], p1);
  // The covariance stays symmetric.
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) EXPECT_NEAR(s.covariance[i][j], s.covariance[j][i], 1e-9);
}

// The per-second process noise (track.noise_fps): the weights scaled to the reference rate are
// the weights themselves, and one second of predictions from an exact state adds the same
// velocity variance, in pixels per second, at 10 fps and at 30 fps.
TEST(Kalman, NoiseScaledPerSecondGrowsTheSameOverOneSecond) {
  const KalmanNoise bytetrack;
  const KalmanNoise same = bytetrack.scaled_to(10, 10);
  EXPECT_DOUBLE_EQ(same.position, bytetrack.position);
  EXPECT_DOUBLE_EQ(same.velocity, bytetrack.velocity);
  EXPECT_DOUBLE_EQ(same.initial_velocity, bytetrack.initial_velocity);
  auto velocity_variance_per_second = [&](double fps) {
    const KalmanNoise noise = bytetrack.scaled_to(fps, 10);
    KalmanState s;
    s.mean = {0, 0, 0.5, 80, 0, 0, 0, 0};  // h = 80, zero covariance
    for (int k = 0; k < static_cast<int>(fps); ++k) kalman_predict(s, noise);
    return s.covariance[4][4] * fps * fps;  // (px / frame)^2 -> (px / s)^2
  };
  EXPECT_NEAR(velocity_variance_per_second(30), velocity_variance_per_second(10), 1e-9);
  // Per frame, the filter at 30 fps is noisier than none and quieter than at 10 fps.
  const KalmanNoise fast = bytetrack.scaled_to(30, 10);
  EXPECT_LT(fast.velocity, bytetrack.velocity);
  EXPECT_NEAR(fast.initial_velocity, bytetrack.initial_velocity / 3, 1e-12);
  EXPECT_THROW(bytetrack.scaled_to(0, 10), toi::Error);
}

}  // namespace
}  // namespace toi::track
