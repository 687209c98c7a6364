#include "track/camera_motion.h"

#include <cmath>

namespace toi::track {
namespace {

constexpr double kPi = 3.14159265358979323846;

// M = blockdiag(A, 1, s, A, 1, s) over [cx, cy, a, h, vcx, vcy, va, vh].
Mat8 state_map(const CameraMotion& m, double scale) {
  Mat8 out{};
  for (int base : {0, 4}) {
    out[base][base] = m.a11, out[base][base + 1] = m.a12;
    out[base + 1][base] = m.a21, out[base + 1][base + 1] = m.a22;
    out[base + 2][base + 2] = 1;
    out[base + 3][base + 3] = scale;
  }
  return out;
}

Mat8 multiply(const Mat8& a, const Mat8& b) {
  Mat8 out{};
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 8; ++k)
      if (a[i][k] != 0)
        for (int j = 0; j < 8; ++j) out[i][j] += a[i][k] * b[k][j];
  return out;
}

Mat8 transpose(const Mat8& a) {
  Mat8 out{};
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) out[i][j] = a[j][i];
  return out;
}

}  // namespace

CameraMotion yaw_motion(double yaw_rate_deg_s, double fps, double focal_px) {
  CameraMotion m;
  if (!(fps > 0) || !(focal_px > 0)) return m;
  m.tx = focal_px * std::tan(yaw_rate_deg_s * kPi / 180.0 / fps);
  return m;
}

void warp_state(KalmanState& state, const CameraMotion& m) {
  if (m.identity()) return;
  const double scale = std::sqrt(std::fabs(m.a11 * m.a22 - m.a12 * m.a21));
  Vec8& x = state.mean;
  const double cx = x[0], cy = x[1], vx = x[4], vy = x[5];
  x[0] = m.a11 * cx + m.a12 * cy + m.tx;
  x[1] = m.a21 * cx + m.a22 * cy + m.ty;
  x[4] = m.a11 * vx + m.a12 * vy;
  x[5] = m.a21 * vx + m.a22 * vy;
  x[3] *= scale;
  x[7] *= scale;
  const Mat8 map = state_map(m, scale);
  state.covariance = multiply(multiply(map, state.covariance), transpose(map));
}

data::Box warp_box(const data::Box& box, const CameraMotion& m) {
  if (m.identity()) return box;
  const double scale = std::sqrt(std::fabs(m.a11 * m.a22 - m.a12 * m.a21));
  const double cx = (box.x1 + box.x2) / 2.0, cy = (box.y1 + box.y2) / 2.0;
  const double x = m.a11 * cx + m.a12 * cy + m.tx, y = m.a21 * cx + m.a22 * cy + m.ty;
  const double hw = box.width() * scale / 2, hh = box.height() * scale / 2;
  return data::Box{static_cast<float>(x - hw), static_cast<float>(y - hh), static_cast<float>(x + hw),
                   static_cast<float>(y + hh)};
}

}  // namespace toi::track
