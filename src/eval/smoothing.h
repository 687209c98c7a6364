#pragma once
// Causal smoothing of each track's importance score over its own past (model.smooth): importance
// is a property of an object over time, and one frame's score is noisy. With weight a in [0, 1)
// per frame and g the frames since the track's previous score,
//   s_t = a^g s_prev + (1 - a^g) x_t,
// so a track scored at every frame and one scored every 10th decay alike. A gap of more than
// kSmoothMaxGap frames (the track was lost) starts afresh: s_t = x_t. Only earlier frames enter,
// so batch scoring (every frame of a drive at once) and streaming give the same scores.
// Standard library only.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "eval/report.h"

namespace toi::eval {

inline constexpr int kSmoothMaxGap = 10;

// Throws toi::Error unless 0 <= a < 1.
void check_smooth_weight(double a);

// The state of every track of a stream, one frame after another.
class TrackScoreSmoother {
 public:
  explicit TrackScoreSmoother(double a);
  // The smoothed score of `track` of `drive` at `frame` given its raw score. Frames of a track
  // must come in increasing order (an earlier or equal frame starts that track afresh).
  double update(const std::string& drive, int track, int frame, double score);

 private:
  struct State {
    int frame = 0;
    double value = 0;
  };
  double a_;
  std::map<std::pair<std::string, int>, State> tracks_;
};

// Smooths every object's score in place, each track (drive, obj_id) in frame order; the order of
// `objects` is kept. a = 0 leaves them as they are.
void smooth_track_scores(std::vector<ScoredObject>& objects, double a);

}  // namespace toi::eval
