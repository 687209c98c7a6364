#include "eval/box_matching.h"

#include <algorithm>
#include <limits>
#include <map>

#include "core/assignment.h"
#include "core/box_iou.h"

namespace toi::eval {

double box_iou(const FrameBox& a, const FrameBox& b) {
  return box_iou_xyxy(a.x1, a.y1, a.x2, a.y2, b.x1, b.y1, b.x2, b.y2);
}

namespace {

// The objects of one frame: matched pairs, missed truths, unmatched predictions.
void match_frame(const std::string& drive_id, const std::vector<const FrameBox*>& truth,
                 const std::vector<const FrameBox*>& predicted, double min_iou, std::vector<ScoredObject>& out,
                 MatchCounts& counts) {
  const int rows = static_cast<int>(truth.size()), cols = static_cast<int>(predicted.size());
  std::vector<double> cost(static_cast<size_t>(rows) * cols, std::numeric_limits<double>::infinity());
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double overlap = box_iou(*truth[r], *predicted[c]);
      if (overlap >= min_iou && overlap > 0) cost[static_cast<size_t>(r) * cols + c] = 1 - overlap;
    }
  std::vector<int> pred_of_truth(rows, -1);
  std::vector<char> pred_used(cols, 0);
  for (auto [r, c] : max_matching_min_cost(cost, rows, cols, 1.0)) pred_of_truth[r] = c, pred_used[c] = 1;
  for (int r = 0; r < rows; ++r) {
    const FrameBox& t = *truth[r];
    const double score = pred_of_truth[r] >= 0 ? predicted[pred_of_truth[r]]->score : 0.0;
    counts.missed += pred_of_truth[r] < 0;
    out.push_back({drive_id, t.frame, t.id, t.label, score});
  }
  for (int c = 0; c < cols; ++c) {
    if (pred_used[c]) continue;
    ++counts.unmatched;
    out.push_back({drive_id, predicted[c]->frame, -predicted[c]->id, 0, predicted[c]->score});
  }
}

}  // namespace

std::vector<ScoredObject> match_to_ground_truth(const std::string& drive_id, const std::vector<FrameBox>& truth,
                                                const std::vector<FrameBox>& predicted, double min_iou,
                                                MatchCounts* counts) {
  std::map<int, std::pair<std::vector<const FrameBox*>, std::vector<const FrameBox*>>> frames;
  for (const auto& b : truth) frames[b.frame].first.push_back(&b);
  for (const auto& b : predicted) frames[b.frame].second.push_back(&b);
  std::vector<ScoredObject> out;
  MatchCounts tally;
  for (const auto& [frame, boxes] : frames) match_frame(drive_id, boxes.first, boxes.second, min_iou, out, tally);
  if (counts) *counts = tally;
  return out;
}

}  // namespace toi::eval
