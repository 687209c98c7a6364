#pragma once
// Intersection over union of two axis-aligned boxes given by their corners (x1, y1, x2, y2):
// the one overlap measure of the tracker's association, the MOTChallenge matching and the
// importance-to-ground-truth matching. 0 when they do not overlap or the union is empty.
// Standard library only.
#include <algorithm>

namespace toi {

inline double box_iou_xyxy(double ax1, double ay1, double ax2, double ay2, double bx1, double by1, double bx2,
                           double by2) {
  const double iw = std::min(ax2, bx2) - std::max(ax1, bx1);
  const double ih = std::min(ay2, by2) - std::max(ay1, by1);
  if (iw <= 0 || ih <= 0) return 0;
  const double inter = iw * ih;
  const double uni = (ax2 - ax1) * (ay2 - ay1) + (bx2 - bx1) * (by2 - by1) - inter;
  return uni > 0 ? inter / uni : 0;
}

}  // namespace toi
