// The "ohnbar" feature set: image-plane stand-ins of Ohn-Bar & Trivedi's 12 per-frame
// attributes, over a window of earlier frames, with the DCT of the whole vector appended
// (features.h documents every column).
#include <algorithm>
#include <array>
#include <cmath>

#include "baselines/feature_detail.h"
#include "baselines/features.h"

namespace toi::baselines {
namespace {

constexpr int kAttributes = 12;
using Attributes = std::array<double, kAttributes>;
constexpr std::array<const char*, kAttributes> kAttributeNames = {
    "height", "h_over_w", "truncation", "occlusion", "lateral", "inv_height",
    "bottom", "angle",    "speed_cx",   "speed_h",   "ego_yaw", "has_ego"};
using detail::kHorizon;
constexpr double kMinHeight = 1e-3;  // frame-relative, guards 1 / h
constexpr float kBorderPx = 1;       // a box within this of the image border touches it

double area(const data::Box& b) {
  return std::max(0.f, b.width()) * static_cast<double>(std::max(0.f, b.height()));
}

double intersection(const data::Box& a, const data::Box& b) {
  const float w = std::min(a.x2, b.x2) - std::max(a.x1, b.x1);
  const float h = std::min(a.y2, b.y2) - std::max(a.y1, b.y1);
  return w <= 0 || h <= 0 ? 0.0 : static_cast<double>(w) * h;
}

// Share outside the image if the box extends beyond it, else 1 if it touches the border, else 0.
double truncation(const data::Box& b, FrameSize size) {
  const double a = area(b);
  const float w = static_cast<float>(size.width), h = static_cast<float>(size.height);
  if (a > 0) {
    const double outside = 1.0 - intersection(b, data::Box{0, 0, w, h}) / a;
    if (outside > 1e-9) return outside;
  }
  const bool touches = b.x1 <= kBorderPx || b.y1 <= kBorderPx || b.x2 >= w - 1 - kBorderPx ||
                       b.y2 >= h - 1 - kBorderPx;
  return touches ? 1.0 : 0.0;
}

// Largest share of object i's box at t covered by an observed box at t that is lower on screen.
double occlusion(const data::Clip& clip, size_t i, int t) {
  const data::Box& b = clip.objects[i].boxes[t];
  const double a = area(b);
  if (a <= 0) return 0;
  double most = 0;
  for (size_t j = 0; j < clip.objects.size(); ++j) {
    const data::ClipObject& other = clip.objects[j];
    if (j == i || t >= static_cast<int>(other.boxes.size()) || !other.observed[t]) continue;
    if (other.boxes[t].y2 > b.y2) most = std::max(most, intersection(b, other.boxes[t]) / a);
  }
  return most;
}

// (d cx, d h) per frame against the latest observed frame p < t; zeros when there is none.
std::pair<double, double> speed(const data::ClipObject& object, int t, FrameSize size) {
  for (int p = t - 1; p >= 0; --p) {
    if (!object.observed[p]) continue;
    const detail::RelBox now = detail::relative(object.boxes[t], size);
    const detail::RelBox past = detail::relative(object.boxes[p], size);
    return {(now.cx() - past.cx()) / (t - p), (now.h() - past.h()) / (t - p)};
  }
  return {0.0, 0.0};
}

Attributes attributes_at(const data::Clip& clip, size_t i, int t, FrameSize size) {
  const data::Box& px = clip.objects[i].boxes[t];
  const detail::RelBox b = detail::relative(px, size);
  const double h = std::max(b.h(), kMinHeight);
  const auto [speed_cx, speed_h] = speed(clip.objects[i], t, size);
  return {b.h(),
          px.height() / std::max(px.width(), 1.0f),
          truncation(px, size),
          occlusion(clip, i, t),
          (b.cx() - 0.5) / h,
          1.0 / h,
          b.bottom(),
          std::atan2(b.cx() - 0.5, b.bottom() - kHorizon),
          speed_cx,
          speed_h,
          detail::ego_yaw_feature(clip),
          clip.yaw_rate_deg_s != 0 ? 1.0 : 0.0};
}

// [12 * (1 + window)]: now, then T-1-k for k = 1..window (current values where unobserved).
std::vector<double> attribute_vector(const data::Clip& clip, size_t i, FrameSize size, int window) {
  const data::ClipObject& object = clip.objects[i];
  const int T = static_cast<int>(object.boxes.size());
  const Attributes now = attributes_at(clip, i, T - 1, size);
  std::vector<double> v(now.begin(), now.end());
  for (int k = 1; k <= window; ++k) {
    const int t = T - 1 - k;
    const Attributes a = t >= 0 && object.observed[t] ? attributes_at(clip, i, t, size) : now;
    v.insert(v.end(), a.begin(), a.end());
  }
  return v;
}

// cos(pi (n + 1/2) k / L) scaled by s_k, [L * L] row k = coefficient k; cached per thread.
const std::vector<double>& dct_basis(size_t L) {
  thread_local std::vector<double> basis;
  thread_local size_t cached = 0;
  if (cached != L) {
    basis.assign(L * L, 0.0);
    const double pi = std::acos(-1.0);
    for (size_t k = 0; k < L; ++k) {
      const double s = std::sqrt((k == 0 ? 1.0 : 2.0) / static_cast<double>(L));
      for (size_t n = 0; n < L; ++n)
        basis[k * L + n] = s * std::cos(pi * (static_cast<double>(n) + 0.5) *
                                        static_cast<double>(k) / static_cast<double>(L));
    }
    cached = L;
  }
  return basis;
}

}  // namespace

std::vector<double> dct_ii(const std::vector<double>& v) {
  const size_t L = v.size();
  const std::vector<double>& basis = dct_basis(L);
  std::vector<double> out(L, 0.0);
  for (size_t k = 0; k < L; ++k)
    for (size_t n = 0; n < L; ++n) out[k] += basis[k * L + n] * v[n];
  return out;
}

namespace detail {

std::vector<std::string> ohnbar_feature_names(int window) {
  std::vector<std::string> names;
  for (int k = 0; k <= window; ++k)
    for (const char* a : kAttributeNames)
      names.push_back(std::string(a) + "@" + (k == 0 ? "0" : "-" + std::to_string(k)));
  const size_t L = names.size();
  for (size_t k = 0; k < L; ++k) names.push_back("dct_" + std::to_string(k));
  return names;
}

void append_ohnbar_rows(const data::Clip& clip, FrameSize size, const BaselineConfig& config,
                        std::vector<float>& out) {
  for (const auto& object : clip.objects) check_object(clip, object);
  for (size_t i = 0; i < clip.objects.size(); ++i) {
    const std::vector<double> v = attribute_vector(clip, i, size, config.ohnbar_window);
    const std::vector<double> dct = dct_ii(v);
    for (double a : v) out.push_back(static_cast<float>(a));
    for (double a : dct) out.push_back(static_cast<float>(a));
  }
}

}  // namespace detail
}  // namespace toi::baselines
