#pragma once
// The MOTChallenge tracking metrics of a tracker's output against ground truth, as the 2D MOT
// 2015 devkit computes them (clearMOTMex + CLEAR_MOT_HUN for CLEAR MOT, IDmeasures for the
// identity measures of Ristani et al. 2016), written as plain functions over per-frame events,
// the way py-motmetrics accumulates them, so that every number can be checked by hand:
//   1. match_frames: per frame, which ground-truth object is matched to which track, which
//      object is missed (FN), which track box is a false positive (FP), which match is an ID
//      switch. A pair can match only when IoU >= 0.5 (distance 1 - IoU <= 0.5).
//   2. counts over those events: count_events (FP, FN, IDs, MOTP's IoU sum),
//      trajectory_coverage (MT / PT / ML), count_fragmentations (FM).
//   3. identity_counts: the one global matching of whole trajectories (IDTP / IDFP / IDFN).
//   4. mot_metrics_of: the ratios (MOTA, MOTP, IDF1, ...) from the counts. The overall row sums
//      the counts of the sequences and recomputes the ratios from the sums, as the devkit does.
// Standard library (and core/) only.
#include <cstdint>
#include <string>
#include <vector>

namespace toi::eval {

// One box of a ground-truth object or of a track in one frame (MOTChallenge's columns).
struct MotBox {
  int frame = 0;  // >= 0 (0-based, as data::parse_mot returns the file's 1-based frames)
  int id = 0;     // object id (ground truth) or track id (tracker); one box per id and frame
  double left = 0, top = 0, width = 0, height = 0;  // pixels
};

struct MotOptions {
  double min_iou = 0.5;  // a pair matches when 1 - IoU <= 1 - min_iou (the devkit's 0.5)
  // What error messages call the two sets of boxes (the CLI passes the file paths).
  std::string gt_origin = "ground truth";
  std::string tracks_origin = "tracks";
};

// Intersection over union of two boxes; 0 when the union is empty (zero-size boxes).
double box_iou(const MotBox& a, const MotBox& b);

// ---- 1. per-frame events ------------------------------------------------------------------

// One ground-truth <-> track correspondence of a frame.
struct MotMatch {
  int gt_id = 0;
  int track_id = 0;
  double iou = 0;
  // The object was last matched (in any earlier frame) to another track, and it is annotated in
  // the previous frame (the devkit's condition: an object that reappears after frames without
  // annotation under a new track id is not counted as a switch).
  bool id_switch = false;
};

// The events of one frame.
struct MotFrame {
  int frame = 0;
  std::vector<MotMatch> matches;     // sorted by gt_id
  std::vector<int> misses;           // ids of the objects present but not matched (FN), sorted
  std::vector<int> false_positives;  // ids of the track boxes not matched (FP), sorted
};

// The devkit's matching, frame by frame, for frames 0 .. the last ground-truth frame (every
// frame, also those without boxes; track boxes after the last ground-truth frame are not scored,
// as the devkit clips the result there; without ground truth, up to the last track frame):
//   a. a correspondence of the previous frame is kept while its IoU stays >= min_iou, even when
//      another track now overlaps the object better;
//   b. the remaining objects and track boxes get the optimal assignment among pairs with IoU >=
//      min_iou: the most matches, then the least total distance 1 - IoU;
//   c. a match is an ID switch when the object was last matched to another track id (the last
//      match, even frames ago) and the object is annotated in the previous frame.
// Throws toi::Error naming options.gt_origin / tracks_origin for a negative frame, a non-finite
// coordinate, a negative size, or an id with two boxes in one frame.
std::vector<MotFrame> match_frames(const std::vector<MotBox>& gt, const std::vector<MotBox>& tracks,
                                   const MotOptions& options = {});

// ---- 2. counts over the events -----------------------------------------------------------

// CLEAR MOT counts of a sequence of frames.
struct EventCounts {
  int64_t frames = 0;           // frames scored
  int64_t gt_boxes = 0;         // ground-truth boxes (matches + misses)
  int64_t track_boxes = 0;      // track boxes scored (matches + false positives)
  int64_t matches = 0;          // true positives
  int64_t false_positives = 0;  // FP
  int64_t misses = 0;           // FN
  int64_t id_switches = 0;      // IDs
  double iou_sum = 0;           // sum of the IoU of every match (MOTP's numerator)
};
EventCounts count_events(const std::vector<MotFrame>& frames);

// How much of each ground-truth trajectory is tracked (the devkit's rule): tracked frames /
// annotated frames < 20 % is mostly lost, <= 80 % partially tracked, above 80 % mostly tracked
// (exactly 80 % is partially tracked in the devkit's code, py-motmetrics calls it mostly tracked).
struct Coverage {
  int64_t gt_trajectories = 0;    // GT: objects with at least one box
  int64_t mostly_tracked = 0;     // MT
  int64_t partially_tracked = 0;  // PT
  int64_t mostly_lost = 0;        // ML
};
Coverage trajectory_coverage(const std::vector<MotFrame>& frames);

// Fragmentations (FM), the devkit's count: per object, between its first and its last tracked
// frame, every change from tracked to untracked. A frame where the object is not annotated counts
// as untracked, so "tracked, not annotated, tracked" is one fragmentation (py-motmetrics looks
// only at the annotated frames and would count none there).
int64_t count_fragmentations(const std::vector<MotFrame>& frames);

// ---- 3. identity measures -----------------------------------------------------------------

// The identity matching of Ristani et al. (the devkit's IDmeasures, py-motmetrics' IDF1): one
// global minimum-cost assignment of whole object trajectories to whole track trajectories, with
// one dummy "unmatched" partner per object and per track, where a pair's cost is the number of
// boxes of either that the pair leaves unmatched (a frame counts where IoU >= min_iou).
struct IdentityCounts {
  int64_t idtp = 0;  // boxes of matched pairs that overlap in their frame
  int64_t idfp = 0;  // track boxes not covered by their matched object (track boxes - IDTP)
  int64_t idfn = 0;  // object boxes not covered by their matched track (gt boxes - IDTP)
};
// The same scoring window as match_frames (track boxes after the last ground-truth frame are
// dropped); the same checks.
IdentityCounts identity_counts(const std::vector<MotBox>& gt, const std::vector<MotBox>& tracks,
                               const MotOptions& options = {});

// ---- 4. metrics ---------------------------------------------------------------------------

// Everything a sequence's (or the overall) row is made of; counts add up over sequences.
struct MotCounts {
  EventCounts events;
  Coverage coverage;
  int64_t fragmentations = 0;
  IdentityCounts identity;
  MotCounts& operator+=(const MotCounts& other);
};

// A row of the table: the counts and the ratios made from them, in percent. A ratio whose
// denominator is 0 is 0 (the devkit forces Prcn and MOTP to 0 there; here every ratio, so that
// a table never shows NaN).
struct MotMetrics {
  std::string name;
  MotCounts counts;
  double idf1 = 0;       // 2 IDTP / (gt boxes + track boxes)
  double idp = 0;        // IDTP / (IDTP + IDFP)
  double idr = 0;        // IDTP / (IDTP + IDFN)
  double recall = 0;     // Rcll: matches / gt boxes
  double precision = 0;  // Prcn: matches / (matches + FP)
  double far = 0;        // FAR: false positives per frame (a count, not a percentage)
  double mota = 0;       // 1 - (FN + FP + IDs) / gt boxes; can be negative
  double motp = 0;       // mean IoU of the matches
};
MotMetrics mot_metrics_of(const std::string& name, const MotCounts& counts);

// Steps 1-4 for one sequence.
MotMetrics evaluate_mot_sequence(const std::string& name, const std::vector<MotBox>& gt,
                                 const std::vector<MotBox>& tracks, const MotOptions& options = {});

// The OVERALL row: counts summed over the sequences, ratios recomputed from the sums.
MotMetrics overall_mot_metrics(const std::vector<MotMetrics>& sequences);

// Fixed-width text table, one row per sequence then OVERALL, the devkit's columns:
// IDF1 IDP IDR Rcll Prcn GT MT PT ML FP FN IDs FM MOTA MOTP (percentages with one decimal).
std::string mot_table(const std::vector<MotMetrics>& sequences);

}  // namespace toi::eval
