#pragma once
// Scoring importance on boxes that are not the ground truth's (a tracker's boxes made of a
// detector's): each frame's predicted boxes are matched to its ground-truth boxes one to one
// by IoU (optimal assignment, IoU >= min_iou), and then
//   a matched pair       -> the ground truth's label with the prediction's score,
//   a ground-truth box with no prediction -> its label with score 0 (the pipeline missed it),
//   a predicted box with no ground truth  -> label 0 with its score (a false alarm).
// So the AP of the result charges the detector's misses and false positives to the pipeline.
// Standard library only.
#include <cstdint>
#include <string>
#include <vector>

#include "eval/report.h"

namespace toi::eval {

struct FrameBox {
  int frame = 0;
  int id = 0;           // track id (ground truth: obj_id)
  double x1 = 0, y1 = 0, x2 = 0, y2 = 0;
  int label = 0;        // ground truth only: 1 important
  double score = 0;     // prediction only: importance in [0, 1]
};

double box_iou(const FrameBox& a, const FrameBox& b);

// How many ground-truth boxes had no prediction, and how many predictions no ground truth.
struct MatchCounts {
  int64_t missed = 0;
  int64_t unmatched = 0;
};

// One ScoredObject per ground-truth box and per unmatched prediction (obj_id: the ground truth's
// id, or for an unmatched prediction -track_id), grouped under `drive_id`; `counts` (optional)
// receives the misses and unmatched predictions.
std::vector<ScoredObject> match_to_ground_truth(const std::string& drive_id, const std::vector<FrameBox>& truth,
                                                const std::vector<FrameBox>& predicted, double min_iou = 0.5,
                                                MatchCounts* counts = nullptr);

}  // namespace toi::eval
