#include "track/kalman.h"

#include <cmath>

#include "core/error.h"

namespace toi::track {
namespace {

using Mat4 = std::array<std::array<double, 4>, 4>;

// Inverse of a symmetric positive-definite 4 x 4 matrix (Gauss-Jordan with partial pivoting).
Mat4 invert(Mat4 a) {
  Mat4 inv{};
  for (int i = 0; i < 4; ++i) inv[i][i] = 1;
  for (int c = 0; c < 4; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(a[r][c]) > std::fabs(a[pivot][c])) pivot = r;
    if (!(std::fabs(a[pivot][c]) > 1e-300)) throw Error("kalman: singular innovation covariance");
    std::swap(a[c], a[pivot]);
    std::swap(inv[c], inv[pivot]);
    const double d = a[c][c];
    for (int k = 0; k < 4; ++k) a[c][k] /= d, inv[c][k] /= d;
    for (int r = 0; r < 4; ++r) {
      if (r == c || a[r][c] == 0) continue;
      const double f = a[r][c];
      for (int k = 0; k < 4; ++k) a[r][k] -= f * a[c][k], inv[r][k] -= f * inv[c][k];
    }
  }
  return inv;
}

}  // namespace

KalmanNoise KalmanNoise::scaled_to(double fps, double reference_fps) const {
  if (!(fps > 0) || !(reference_fps > 0)) throw Error("kalman: frame rates must be > 0");
  const double dt_ratio = reference_fps / fps;  // this rate's frame time over the reference's
  const double process = std::pow(dt_ratio, 1.5);  // every process std
  KalmanNoise out = *this;
  out.position *= process;
  out.velocity *= process;
  out.aspect *= process;
  out.aspect_velocity *= process;
  out.initial_velocity *= dt_ratio;
  return out;
}

Vec4 box_to_measurement(const data::Box& box) {
  const double w = box.width(), h = box.height();
  return {box.x1 + w / 2, box.y1 + h / 2, h > 0 ? w / h : 0, h};
}

data::Box measurement_to_box(const Vec4& z) {
  const double h = z[3], w = z[2] * z[3];
  return data::Box{static_cast<float>(z[0] - w / 2), static_cast<float>(z[1] - h / 2),
                   static_cast<float>(z[0] + w / 2), static_cast<float>(z[1] + h / 2)};
}

data::Box state_box(const KalmanState& state) {
  return measurement_to_box({state.mean[0], state.mean[1], state.mean[2], state.mean[3]});
}

KalmanState kalman_initiate(const data::Box& box, const KalmanNoise& noise) {
  const Vec4 z = box_to_measurement(box);
  const double h = z[3], p = 2 * noise.measurement * h, v = noise.initial_velocity * h;
  const Vec8 std_dev = {p, p, 1e-2, p, v, v, 1e-5, v};
  KalmanState s;
  for (int i = 0; i < 4; ++i) s.mean[i] = z[i];
  for (int i = 0; i < 8; ++i) s.covariance[i][i] = std_dev[i] * std_dev[i];
  return s;
}

void kalman_predict(KalmanState& s, const KalmanNoise& noise) {
  const double h = s.mean[3], sp = noise.position * h, sv = noise.velocity * h;
  const Vec8 std_dev = {sp, sp, noise.aspect, sp, sv, sv, noise.aspect_velocity, sv};
  // F = [[I, I], [0, I]]: position += velocity.
  for (int i = 0; i < 4; ++i) s.mean[i] += s.mean[i + 4];
  Mat8& p = s.covariance;
  Mat8 fp = p;  // F P: row i += row i + 4 for i < 4
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 8; ++k) fp[i][k] += p[i + 4][k];
  Mat8 fpf = fp;  // (F P) F^T: column j += column j + 4 for j < 4
  for (int r = 0; r < 8; ++r)
    for (int j = 0; j < 4; ++j) fpf[r][j] += fp[r][j + 4];
  for (int i = 0; i < 8; ++i) fpf[i][i] += std_dev[i] * std_dev[i];
  p = fpf;
}

void kalman_update(KalmanState& s, const data::Box& box, const KalmanNoise& noise) {
  const Vec4 z = box_to_measurement(box);
  const double h = s.mean[3], m = noise.measurement * h;
  const Vec4 r_std = {m, m, noise.aspect_measurement, m};
  const Mat8& p = s.covariance;
  // H = [I 0]: S = P[:4, :4] + R, P H^T = P[:, :4].
  Mat4 innovation_cov{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) innovation_cov[i][j] = p[i][j] + (i == j ? r_std[i] * r_std[i] : 0);
  const Mat4 s_inv = invert(innovation_cov);
  std::array<std::array<double, 4>, 8> gain{};  // K = P H^T S^-1: [8 x 4]
  for (int r = 0; r < 8; ++r)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) gain[r][j] += p[r][k] * s_inv[k][j];
  Vec4 innovation;
  for (int i = 0; i < 4; ++i) innovation[i] = z[i] - s.mean[i];
  for (int r = 0; r < 8; ++r)
    for (int j = 0; j < 4; ++j) s.mean[r] += gain[r][j] * innovation[j];
  // P <- (I - K H) P = P - K P[:4, :].
  Mat8 updated = p;
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < 4; ++j) updated[r][c] -= gain[r][j] * p[j][c];
  s.covariance = updated;
}

}  // namespace toi::track
