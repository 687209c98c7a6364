#include "synth/detections.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "core/error.h"

namespace toi::synth {
namespace {

// Scores of true boxes: kTrueScore for a large, fully visible box, up to kSmallPenalty less as
// its height falls from kSmallBoxPx to 0, and up to kOcclusionPenalty less as it is occluded.
// The smallest annotated boxes (10 px, 15 % visible) come out near 0.4, above most false
// positives but below a tracker's usual high-score threshold of 0.5-0.6.
constexpr double kTrueScore = 0.92;
constexpr double kSmallBoxPx = 60.0;
constexpr double kSmallPenalty = 0.3;
constexpr double kOcclusionPenalty = 0.3;
// False positives score around kFalseScore, with kFalseSpread times the true boxes' noise.
constexpr double kFalseScore = 0.35;
constexpr double kFalseSpread = 2.0;
constexpr double kMaxFalsePerFrame = 20.0;  // Poisson sampling by products of uniforms stays exact
constexpr double kMinBoxPx = 1.0;           // narrower or lower after clipping: dropped

// Where false positives stand: on the road plane this far ahead (m) and at most this far to
// the side (m): the carriageway, parking strips and sidewalks of the ego's road.
constexpr double kFalseNearM = 6.0, kFalseFarM = 45.0, kFalseLateralM = 10.0;

// Sizes of the false positives' shapes: a vehicle seen from any side, a person, a cyclist.
struct FalseShape {
  double height_m, width_lo_m, width_hi_m;
};
constexpr FalseShape kFalseShapes[] = {{1.5, 1.7, 4.4}, {1.75, 0.5, 0.8}, {1.8, 0.6, 1.8}};
constexpr double kFalseShapeWeights[] = {0.55, 0.30, 0.15};
constexpr double kFalseSizeSpread = 0.15;  // shapes scaled by a uniform factor 1 +- this

double clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }

void check_range(const char* key, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi))
    throw Error(std::string("synth.detections.") + key, 0,
                "expected " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " +
                    std::to_string(value));
}

// Number of events of a Poisson(mean) process (Knuth: multiply uniforms until below e^-mean).
int poisson(Rng& rng, double mean) {
  const double limit = std::exp(-mean);
  int count = 0;
  for (double p = rng.uniform(); p > limit; p *= rng.uniform()) ++count;
  return count;
}

double true_score(const VisibleObject& object, double noise) {
  const double small = std::max(0.0, 1.0 - object.box.height() / kSmallBoxPx);
  const double occluded = 1.0 - clamp01(object.visible_fraction);
  return clamp01(kTrueScore - kSmallPenalty * small - kOcclusionPenalty * occluded + noise);
}

bool by_descending_score(const data::Detection& a, const data::Detection& b) {
  return std::make_tuple(-a.score, a.box.x1, a.box.y1, a.box.x2, a.box.y2) <
         std::make_tuple(-b.score, b.box.x1, b.box.y1, b.box.x2, b.box.y2);
}

}  // namespace

void check_detection_config(const DetectionSimConfig& c) {
  check_range("miss_rate", c.miss_rate, 0, 1);
  check_range("miss_persistence", c.miss_persistence, 0, 1);
  check_range("false_positives_per_frame", c.false_positives_per_frame, 0, kMaxFalsePerFrame);
  check_range("jitter", c.jitter, 0, 0.5);
  check_range("score_noise", c.score_noise, 0, 1);
}

double standard_normal(Rng& rng) {
  double sum = 0;
  for (int i = 0; i < 12; ++i) sum += rng.uniform();
  return sum - 6.0;
}

std::optional<data::Box> clip_box(data::Box box, int width, int height) {
  box.x1 = std::max(box.x1, 0.0f);
  box.y1 = std::max(box.y1, 0.0f);
  box.x2 = std::min(box.x2, static_cast<float>(width));
  box.y2 = std::min(box.y2, static_cast<float>(height));
  if (!(box.width() >= kMinBoxPx) || !(box.height() >= kMinBoxPx)) return std::nullopt;
  return box;
}

DetectorSim::DetectorSim(const DetectionSimConfig& config, const Camera& camera, uint64_t seed)
    : config_(config),
      camera_(camera),
      miss_rng_(hash3(seed, 1)),
      box_rng_(hash3(seed, 2)),
      false_rng_(hash3(seed, 3)) {}

std::vector<data::Detection> DetectorSim::detect(int frame, std::vector<VisibleObject> objects) {
  // the streams advance per object in obj_id order, whatever order the caller lists them in
  std::sort(objects.begin(), objects.end(),
            [](const VisibleObject& a, const VisibleObject& b) { return a.obj_id < b.obj_id; });
  std::vector<data::Detection> out;
  for (const VisibleObject& object : objects) {
    const bool missed = step_miss_chain(object.obj_id);
    if (auto det = observe(frame, object, missed)) out.push_back(*det);
  }
  for (const auto& det : false_positives(frame)) out.push_back(det);
  std::sort(out.begin(), out.end(), by_descending_score);
  return out;
}

// Two-state chain with stationary miss probability m and lag-one correlation rho:
// P(miss | missed before) = m + rho (1 - m), P(miss | detected before) = m (1 - rho); an object
// new in view starts from the stationary distribution, so every frame's miss probability is m.
bool DetectorSim::step_miss_chain(int obj_id) {
  const double m = config_.miss_rate, rho = config_.miss_persistence;
  const auto it = missed_.find(obj_id);
  const double p = it == missed_.end() ? m : it->second ? m + rho * (1 - m) : m * (1 - rho);
  const bool missed = miss_rng_.uniform() < p;
  missed_[obj_id] = missed;
  return missed;
}

// The jittered, clipped box and its score; the noise is drawn even for a missed object, so the
// miss rate does not change the other boxes' noise.
std::optional<data::Detection> DetectorSim::observe(int frame, const VisibleObject& object,
                                                    bool missed) {
  const data::Box& b = object.box;
  const double sx = config_.jitter * b.width(), sy = config_.jitter * b.height();
  data::Box noisy = b;
  noisy.x1 += static_cast<float>(sx * standard_normal(box_rng_));
  noisy.y1 += static_cast<float>(sy * standard_normal(box_rng_));
  noisy.x2 += static_cast<float>(sx * standard_normal(box_rng_));
  noisy.y2 += static_cast<float>(sy * standard_normal(box_rng_));
  const double score = true_score(object, config_.score_noise * standard_normal(box_rng_));
  if (missed) return std::nullopt;
  const auto clipped = clip_box(noisy, camera_.width, camera_.height);
  if (!clipped) return std::nullopt;
  data::Detection det;
  det.frame = frame;
  det.box = *clipped;
  det.score = score;
  return det;
}

std::vector<data::Detection> DetectorSim::false_positives(int frame) {
  std::vector<data::Detection> out;
  const int count = poisson(false_rng_, config_.false_positives_per_frame);
  for (int i = 0; i < count; ++i) {
    const data::Box box = false_positive_box();
    const double noise = kFalseSpread * config_.score_noise * standard_normal(false_rng_);
    const auto clipped = clip_box(box, camera_.width, camera_.height);
    if (!clipped) continue;
    data::Detection det;
    det.frame = frame;
    det.box = *clipped;
    det.score = clamp01(kFalseScore + noise);
    out.push_back(det);
  }
  return out;
}

// A road-user-sized box standing on the road plane kFalseNearM..kFalseFarM ahead, its centre
// column inside the image and within kFalseLateralM of the camera's axis. Its foot row is inside
// the image at every such distance and its centre column too, so clipping keeps at least half of
// its width and never drops it.
data::Box DetectorSim::false_positive_box() {
  const Camera& c = camera_;
  const FalseShape& shape = kFalseShapes[false_rng_.pick(kFalseShapeWeights, 3)];
  const double z = false_rng_.uniform(kFalseNearM, kFalseFarM);
  const double u_lo = std::max(0.0, c.cx - c.f * kFalseLateralM / z);
  const double u_hi = std::min(double(c.width), c.cx + c.f * kFalseLateralM / z);
  const double u = false_rng_.uniform(u_lo, u_hi);
  const double scale = false_rng_.uniform(1 - kFalseSizeSpread, 1 + kFalseSizeSpread);
  const double width_px = c.f * scale * false_rng_.uniform(shape.width_lo_m, shape.width_hi_m) / z;
  const double height_px = c.f * scale * shape.height_m / z;
  const double foot = c.cy + c.f * c.mount_height / z;
  return data::Box{static_cast<float>(u - width_px / 2), static_cast<float>(foot - height_px),
                   static_cast<float>(u + width_px / 2), static_cast<float>(foot)};
}

}  // namespace toi::synth
