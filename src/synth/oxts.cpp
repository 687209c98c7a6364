#include "synth/oxts.h"

#include <cmath>
#include <cstdint>
#include <cstdio>

namespace toi::synth {
namespace {
constexpr double kLat0 = 49.011, kLon0 = 8.4235, kEarth = 6378137.0, kGravity = 9.81;

double gauss(Rng& r, double sigma) {  // sum of uniforms: deterministic and portable
  double s = 0;
  for (int i = 0; i < 4; ++i) s += r.uniform() - 0.5;
  return s * sigma * 1.7320508;
}
}  // namespace

std::string format_oxts(const EgoState& e, Rng& r) {
  double h = std::fmod(e.heading, 2 * M_PI);
  if (h > M_PI) h -= 2 * M_PI;
  if (h < -M_PI) h += 2 * M_PI;
  const double lat = kLat0 + e.y / kEarth * 180.0 / M_PI;
  const double lon = kLon0 + e.x / (kEarth * std::cos(kLat0 * M_PI / 180.0)) * 180.0 / M_PI;
  const double alt = 114.0 + 1.5 * std::sin(e.x / 260.0) + 1.1 * std::cos(e.y / 310.0);
  const double lat_acc = e.v * e.yaw_rate;
  const double roll = 0.012 - 0.004 * lat_acc + gauss(r, 0.0008);
  const double pitch = 0.008 - 0.004 * e.accel + gauss(r, 0.0008);
  const double vf = e.v + gauss(r, 0.01), vl = gauss(r, 0.02), vu = gauss(r, 0.01);
  const double ax = e.accel + gauss(r, 0.08), ay = lat_acc + gauss(r, 0.08), az = kGravity + gauss(r, 0.06);
  const double wz = e.yaw_rate + gauss(r, 0.0015);
  const double v[30] = {lat, lon, alt, roll, pitch, h,
                        e.v * std::sin(h), e.v * std::cos(h), vf, vl, vu,
                        ax, ay, az, ax - 0.02, ay + 0.01, az - 0.01,
                        gauss(r, 0.004), gauss(r, 0.004), wz, gauss(r, 0.004), gauss(r, 0.004), wz + gauss(r, 0.0005),
                        0.05 + 0.1 * r.uniform(), 0.02 + 0.02 * r.uniform(), 4, double(8 + r.range(0, 3)), 5, 5, 6};
  std::string line;
  char buf[48];
  for (int i = 0; i < 30; ++i) {
    if (i >= 25)
      std::snprintf(buf, sizeof buf, "%d", static_cast<int>(v[i]));
    else
      std::snprintf(buf, sizeof buf, "%.14g", v[i]);
    if (i) line += ' ';
    line += buf;
  }
  return line + "\n";
}

std::string format_timestamp(double seconds) {
  const auto ns = static_cast<int64_t>(std::llround(seconds * 1e9));
  const int64_t sec = ns / 1000000000, frac = ns % 1000000000;
  char buf[64];
  std::snprintf(buf, sizeof buf, "2011-09-26 %02d:%02d:%02d.%09lld", int(sec / 3600 % 24), int(sec / 60 % 60),
                int(sec % 60), static_cast<long long>(frac));
  return buf;
}

}  // namespace toi::synth
