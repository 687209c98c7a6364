#pragma once
// The simulated detector of `toi synth`: turns the annotated boxes of each frame into what a good
// modern detector would report, MOT det.txt rows without track ids (DIR/detections/XXXX.txt),
// the input of the online tracker. Per frame (config: DetectionSimConfig, docs/synth.md):
// - misses: each annotated object is dropped with probability miss_rate. Per object a two-state
//   Markov chain (detected / missed) with that stationary miss probability and lag-one
//   correlation miss_persistence: misses come in bursts.
// - jitter: Gaussian noise on each edge, sd = jitter * box width (x1, x2) or height (y1, y2).
// - scores: high for large, unoccluded boxes, lower for small or occluded ones, plus noise.
// - false positives: Poisson(false_positives_per_frame) boxes of road-user sizes standing on the
//   ground 6-45 m ahead, with low scores.
// Boxes are clipped to the image, those narrower or lower than 1 px after clipping are dropped;
// scores are clamped to [0, 1]. Deterministic: three xoshiro256** streams from one seed (misses,
// box noise, false positives) whose draws per object do not depend on the other knobs, so each
// knob changes only its own part of the output.
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "data/types.h"
#include "synth/config.h"
#include "synth/random.h"
#include "synth/render.h"

namespace toi::synth {

// An annotated object of one frame, as the detector is shown it.
struct VisibleObject {
  int obj_id = 0;               // stable over the drive: keys the object's miss chain
  data::Box box;                // the TOI box, pixels x1y1x2y2
  double visible_fraction = 1;  // visible pixels / unoccluded projection, in (0, 1]
};

// Throws toi::Error naming the synth.detections key that is out of range.
void check_detection_config(const DetectionSimConfig& config);

// A standard normal draw as the sum of 12 uniforms minus 6 (variance 1, bounded by +-6): only
// additions, so the same on every machine and standard library.
double standard_normal(Rng& rng);

// Box clipped to [0, width] x [0, height]; nullopt when narrower or lower than 1 px after it.
std::optional<data::Box> clip_box(data::Box box, int width, int height);

class DetectorSim {
 public:
  // One per drive: `camera` places the false positives on its road and bounds the boxes.
  DetectorSim(const DetectionSimConfig& config, const Camera& camera, uint64_t seed);

  // The detections of `frame` (0-based; call once per frame, in order), sorted by descending
  // score: the objects not missed, jittered and clipped, then false positives among them.
  std::vector<data::Detection> detect(int frame, std::vector<VisibleObject> objects);

 private:
  bool step_miss_chain(int obj_id);  // true: missed in this frame
  std::optional<data::Detection> observe(int frame, const VisibleObject& object, bool missed);
  std::vector<data::Detection> false_positives(int frame);
  data::Box false_positive_box();

  DetectionSimConfig config_;
  Camera camera_;
  Rng miss_rng_, box_rng_, false_rng_;
  std::map<int, bool> missed_;  // per obj_id: the chain's state at the object's last frame in view
};

}  // namespace toi::synth
