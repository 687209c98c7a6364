#include "eval/smoothing.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

#include "core/error.h"

namespace toi::eval {

void check_smooth_weight(double a) {
  if (!(a >= 0.0 && a < 1.0))
    throw Error("model.smooth: expected a weight in [0, 1) (0 = no smoothing), got " + std::to_string(a));
}

TrackScoreSmoother::TrackScoreSmoother(double a) : a_(a) { check_smooth_weight(a); }

double TrackScoreSmoother::update(const std::string& drive, int track, int frame, double score) {
  auto [it, fresh] = tracks_.try_emplace({drive, track});
  State& s = it->second;
  const int gap = frame - s.frame;
  if (fresh || gap <= 0 || gap > kSmoothMaxGap || a_ == 0.0) {
    s.value = score;
  } else {
    const double w = std::pow(a_, gap);
    s.value = w * s.value + (1.0 - w) * score;
  }
  s.frame = frame;
  return s.value;
}

void smooth_track_scores(std::vector<ScoredObject>& objects, double a) {
  check_smooth_weight(a);
  if (a == 0.0) return;
  std::vector<size_t> order(objects.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t i, size_t j) {
    const auto& p = objects[i];
    const auto& q = objects[j];
    return std::tie(p.drive_id, p.obj_id, p.frame) < std::tie(q.drive_id, q.obj_id, q.frame);
  });
  TrackScoreSmoother smoother(a);
  for (size_t i : order) {
    auto& o = objects[i];
    o.score = smoother.update(o.drive_id, o.obj_id, o.frame, o.score);
  }
}

}  // namespace toi::eval
