#include "prep/lanes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "prep/flow.h"

namespace toi::prep {

int FrameLanes::num_lanes() const { return int(std::count(valid.begin(), valid.end(), true)); }

std::array<float, kLaneRows> lane_rows(const LaneConfig& config) {
  std::array<float, kLaneRows> rows{};
  for (int r = 0; r < kLaneRows; ++r)
    rows[r] = float(config.row_bottom + (config.row_top - config.row_bottom) * r / (kLaneRows - 1));
  return rows;
}

namespace {

// x of a polyline (sorted by y ascending) at row y: linear interpolation inside, extrapolation
// from the nearest end segment outside.
float x_at(const Polyline& lane, float y) {
  if (lane.size() == 1) return lane[0].x;
  size_t i = 1;
  if (y <= lane.front().y) i = 1;
  else if (y >= lane.back().y) i = lane.size() - 1;
  else
    while (i < lane.size() - 1 && lane[i].y < y) ++i;
  const cv::Point2f a = lane[i - 1], b = lane[i];
  if (b.y == a.y) return 0.5f * (a.x + b.x);
  return a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y);
}

// Sorts by y ascending and removes points of repeated y (keeps the first).
Polyline sorted_by_y(Polyline lane) {
  std::stable_sort(lane.begin(), lane.end(), [](auto& a, auto& b) { return a.y < b.y; });
  Polyline out;
  for (const auto& p : lane)
    if (out.empty() || p.y > out.back().y) out.push_back(p);
  return out;
}

}  // namespace

FrameLanes resample_lanes(const std::vector<Polyline>& lanes, const LaneConfig& config) {
  const auto rows = lane_rows(config);
  struct Candidate {
    Polyline lane;  // sorted by y ascending
    float bottom_x;
  };
  std::vector<Candidate> candidates;
  for (const auto& raw : lanes) {
    Polyline lane = sorted_by_y(raw);
    if (lane.size() < 2) continue;
    candidates.push_back({lane, std::clamp(x_at(lane, rows[0]), 0.f, 1.f)});
  }
  if (candidates.size() > size_t(kMaxLanes)) {
    std::stable_sort(candidates.begin(), candidates.end(), [](auto& a, auto& b) {
      return std::abs(a.bottom_x - 0.5f) < std::abs(b.bottom_x - 0.5f);
    });
    candidates.resize(kMaxLanes);
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](auto& a, auto& b) { return a.bottom_x < b.bottom_x; });
  FrameLanes out;
  for (size_t l = 0; l < candidates.size(); ++l) {
    out.valid[l] = true;
    for (int r = 0; r < kLaneRows; ++r) {
      out.points[(l * kLaneRows + r) * 2] = std::clamp(x_at(candidates[l].lane, rows[r]), 0.f, 1.f);
      out.points[(l * kLaneRows + r) * 2 + 1] = rows[r];
    }
    Polyline drawn(candidates[l].lane.rbegin(), candidates[l].lane.rend());  // bottom to top
    out.polylines.push_back(drawn);
  }
  return out;
}

FrameLanes lanes_from_culane(const std::vector<data::Lane>& lanes, int width, int height,
                             const LaneConfig& config) {
  std::vector<Polyline> normalised;
  for (const auto& lane : lanes) {
    Polyline p;
    for (const auto& [x, y] : lane.points) p.emplace_back(x / float(width), y / float(height));
    normalised.push_back(p);
  }
  return resample_lanes(normalised, config);
}

// ---- detector ---------------------------------------------------------------------------

namespace {

constexpr int kTrackRows = 24;  // a detected lane is kept as x at these rows of the ROI

struct Segment {
  cv::Point2f a, b;  // a.y < b.y
  float length() const { return float(cv::norm(b - a)); }
};

struct Group {
  std::vector<cv::Point2f> points;  // samples along the member segments
  std::vector<float> weights;
  double support = 0;               // summed segment length (px)
  double a = 0, b = 0;              // current linear fit x = a + b * y
  void refit() {
    double sw = 0, sy = 0, sx = 0, syy = 0, sxy = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      const double w = weights[i], y = points[i].y, x = points[i].x;
      sw += w; sy += w * y; sx += w * x; syy += w * y * y; sxy += w * x * y;
    }
    const double det = sw * syy - sy * sy;
    if (std::abs(det) < 1e-9) { a = sx / sw; b = 0; return; }
    b = (sw * sxy - sy * sx) / det;
    a = (sx - b * sy) / sw;
  }
  void add(const Segment& s) {
    const int n = std::max(2, int(s.length() / 3));
    for (int i = 0; i <= n; ++i) {
      points.push_back(s.a + (s.b - s.a) * (float(i) / n));
      weights.push_back(s.length() / (n + 1));
    }
    support += s.length();
    refit();
  }
};

// Weighted least squares x = c0 + c1 y + c2 y^2 (degree 1 when the span is short).
std::array<double, 3> fit_poly(const Group& g, double min_span_for_quadratic) {
  double ymin = 1e9, ymax = -1e9;
  for (auto& p : g.points) { ymin = std::min<double>(ymin, p.y); ymax = std::max<double>(ymax, p.y); }
  const int degree = (ymax - ymin) >= min_span_for_quadratic ? 2 : 1;
  cv::Mat A(int(g.points.size()), degree + 1, CV_64F), bvec(int(g.points.size()), 1, CV_64F);
  for (int i = 0; i < A.rows; ++i) {
    const double w = std::sqrt(g.weights[i]), y = g.points[i].y;
    for (int d = 0; d <= degree; ++d) A.at<double>(i, d) = w * std::pow(y, d);
    bvec.at<double>(i) = w * g.points[i].x;
  }
  cv::Mat c;
  cv::solve(A, bvec, c, cv::DECOMP_SVD);
  std::array<double, 3> out{0, 0, 0};
  for (int d = 0; d <= degree; ++d) out[d] = c.at<double>(d);
  return out;
}

}  // namespace

LaneDetector::LaneDetector(const LaneConfig& config) : config_(config) {}

void LaneDetector::reset() { previous_.clear(); }

FrameLanes LaneDetector::detect(const cv::Mat& frame_rgb) {
  const auto& dc = config_.detector;
  const int S = dc.work_size;
  cv::Mat frame = resize_frame(frame_rgb, S);
  const int top = std::clamp(int(dc.roi_top * S), 0, S - 2);
  const cv::Rect roi(0, top, S, S - top);

  // Cues: a marking is a thin ridge brighter than the road beside it (horizontal white top-hat,
  // which ignores wide bright areas such as sidewalks), white or yellow in colour, AND an edge.
  cv::Mat hsv, gray, ridge, colour, yellow, edges;
  cv::cvtColor(frame(roi), hsv, cv::COLOR_RGB2HSV);
  cv::cvtColor(frame(roi), gray, cv::COLOR_RGB2GRAY);
  const int kernel = std::max(3, S / 40) | 1;
  cv::morphologyEx(gray, ridge, cv::MORPH_TOPHAT, cv::getStructuringElement(cv::MORPH_RECT, {kernel, 1}));
  cv::threshold(ridge, ridge, dc.ridge_min_contrast, 255, cv::THRESH_BINARY);
  cv::inRange(hsv, cv::Scalar(0, 0, dc.white_min_value), cv::Scalar(180, dc.white_max_saturation, 255), colour);
  cv::inRange(hsv, cv::Scalar(15, 80, 120), cv::Scalar(35, 255, 255), yellow);
  colour = (colour | yellow) & ridge;
  cv::dilate(colour, colour, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  cv::Canny(gray, edges, dc.canny_low, dc.canny_high);
  edges &= colour;

  std::vector<cv::Vec4i> lines;
  cv::HoughLinesP(edges, lines, 1, CV_PI / 180, dc.hough_threshold, dc.hough_min_length, dc.hough_max_gap);

  std::vector<Segment> segments;
  for (const auto& l : lines) {
    cv::Point2f a(float(l[0]), float(l[1] + top)), b(float(l[2]), float(l[3] + top));
    if (a.y > b.y) std::swap(a, b);
    const float dx = b.x - a.x, dy = b.y - a.y;
    if (dy < 1e-3f || std::abs(dy / (dx == 0 ? 1e-6f : dx)) < dc.min_abs_slope) continue;
    segments.push_back({a, b});
  }
  std::sort(segments.begin(), segments.end(), [](auto& s, auto& t) { return s.length() > t.length(); });

  // Grouping: a segment joins the group whose current line passes nearest its midpoint, within a
  // tolerance that shrinks towards the horizon (perspective), and with a similar direction.
  const double horizon = top;
  std::vector<Group> groups;
  for (const auto& s : segments) {
    const cv::Point2f mid = (s.a + s.b) * 0.5f;
    const double depth = std::max(0.25, (mid.y - horizon) / (S - horizon));
    const double tol = dc.group_distance * S * depth;
    const double slope = (s.b.x - s.a.x) / (s.b.y - s.a.y);
    int best = -1;
    double best_d = tol;
    for (size_t g = 0; g < groups.size(); ++g) {
      const double d = std::abs(groups[g].a + groups[g].b * mid.y - mid.x);
      if (d < best_d && std::abs(groups[g].b - slope) < 0.8) { best_d = d; best = int(g); }
    }
    if (best < 0) {
      groups.emplace_back();
      best = int(groups.size()) - 1;
    }
    groups[best].add(s);
  }

  // Fit each supported group and sample it at fixed rows from the bottom up to its top support.
  std::vector<std::vector<float>> tracks;  // x at kTrackRows rows (NaN outside the lane)
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto track_y = [&](int r) { return float(S - 1 - (S - 1 - top) * double(r) / (kTrackRows - 1)); };
  for (const auto& g : groups) {
    if (g.support < dc.min_support) continue;
    float ymin = float(S), ymax = 0;
    for (auto& p : g.points) { ymin = std::min(ymin, p.y); ymax = std::max(ymax, p.y); }
    if (ymax - ymin < dc.min_span * (S - top)) continue;  // short blobs: crosswalks, stop lines
    const auto c = fit_poly(g, 0.3 * (S - top));
    std::vector<float> xs(kTrackRows, nan);
    int n = 0;
    for (int r = 0; r < kTrackRows; ++r) {
      const float y = track_y(r);
      if (y < ymin - 2) break;
      const float x = float(c[0] + c[1] * y + c[2] * y * y);
      if (x < -0.1f * S || x > 1.1f * S) continue;
      xs[r] = x;
      ++n;
    }
    if (n >= 3) tracks.push_back(xs);
  }

  // Merge tracks that describe the same lane (both edges of one marking, or broken dashes).
  auto mean_gap = [&](const std::vector<float>& p, const std::vector<float>& q) {
    double sum = 0;
    int n = 0;
    for (int r = 0; r < kTrackRows; ++r)
      if (!std::isnan(p[r]) && !std::isnan(q[r])) { sum += std::abs(p[r] - q[r]); ++n; }
    return n ? sum / n : 1e9;
  };
  for (size_t i = 0; i < tracks.size(); ++i)
    for (size_t j = i + 1; j < tracks.size();) {
      if (mean_gap(tracks[i], tracks[j]) < dc.group_distance * S * 0.6) {
        for (int r = 0; r < kTrackRows; ++r) {
          if (std::isnan(tracks[i][r])) tracks[i][r] = tracks[j][r];
          else if (!std::isnan(tracks[j][r])) tracks[i][r] = 0.5f * (tracks[i][r] + tracks[j][r]);
        }
        tracks.erase(tracks.begin() + long(j));
      } else {
        ++j;
      }
    }

  // Temporal smoothing: each lane is matched to the nearest lane of the previous frame.
  std::vector<Polyline> lanes;
  std::vector<Polyline> prev = previous_;
  for (auto& xs : tracks) {
    Polyline lane;
    for (int r = 0; r < kTrackRows; ++r)
      if (!std::isnan(xs[r])) lane.emplace_back(xs[r] / S, track_y(r) / S);
    if (dc.smoothing > 0) {
      int best = -1;
      double best_d = dc.group_distance;
      for (size_t p = 0; p < prev.size(); ++p) {
        double sum = 0;
        for (auto& pt : lane) sum += std::abs(pt.x - x_at(sorted_by_y(prev[p]), pt.y));
        const double d = sum / lane.size();
        if (d < best_d) { best_d = d; best = int(p); }
      }
      if (best >= 0) {
        const Polyline old = sorted_by_y(prev[best]);
        for (auto& pt : lane)
          if (pt.y >= old.front().y - 1e-6f && pt.y <= old.back().y + 1e-6f)
            pt.x = float(dc.smoothing * x_at(old, pt.y) + (1 - dc.smoothing) * pt.x);
        prev.erase(prev.begin() + best);
      }
    }
    lanes.push_back(lane);
  }
  FrameLanes out = resample_lanes(lanes, config_);
  previous_ = out.polylines;
  return out;
}

// ---- scoring ----------------------------------------------------------------------------

std::vector<int> hungarian(const std::vector<std::vector<double>>& cost) {
  const int rows = int(cost.size());
  if (rows == 0) return {};
  const int cols = int(cost[0].size());
  for (const auto& r : cost)
    if (int(r.size()) != cols) throw Error("hungarian: ragged cost matrix");
  // Square it with zero-cost padding, then the classic O(n^3) potentials method (1-based).
  const int n = std::max(rows, cols);
  auto c = [&](int i, int j) { return (i < rows && j < cols) ? cost[i][j] : 0.0; };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(n + 1, 0);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(n + 1, inf);
    std::vector<bool> used(n + 1, false);
    do {
      used[j0] = true;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = c(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) { minv[j] = cur; way[j] = j0; }
        if (minv[j] < delta) { delta = minv[j]; j1 = j; }
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) { u[p[j]] += delta; v[j] -= delta; }
        else minv[j] -= delta;
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> assignment(rows, -1);
  for (int j = 1; j <= n; ++j)
    if (p[j] >= 1 && p[j] <= rows && j <= cols) assignment[p[j] - 1] = j - 1;
  return assignment;
}

LaneMatch match_lanes(const std::vector<Polyline>& predicted, const std::vector<Polyline>& truth,
                      int width, int height, int line_width, double iou_threshold) {
  auto draw = [&](const Polyline& lane) {
    cv::Mat m = cv::Mat::zeros(height, width, CV_8UC1);
    std::vector<cv::Point> pts;
    for (const auto& p : lane) pts.emplace_back(int(std::lround(p.x)), int(std::lround(p.y)));
    if (pts.size() >= 2) cv::polylines(m, pts, false, cv::Scalar(1), line_width, cv::LINE_8);
    return m;
  };
  std::vector<cv::Mat> pm, tm;
  for (const auto& l : predicted) pm.push_back(draw(l));
  for (const auto& l : truth) tm.push_back(draw(l));
  LaneMatch out;
  if (pm.empty() || tm.empty()) {
    out.false_positives = int(pm.size());
    out.false_negatives = int(tm.size());
    return out;
  }
  std::vector<std::vector<double>> iou(pm.size(), std::vector<double>(tm.size(), 0));
  std::vector<std::vector<double>> cost = iou;
  for (size_t i = 0; i < pm.size(); ++i)
    for (size_t j = 0; j < tm.size(); ++j) {
      const double inter = cv::countNonZero(pm[i] & tm[j]);
      const double uni = cv::countNonZero(pm[i] | tm[j]);
      iou[i][j] = uni > 0 ? inter / uni : 0;
      cost[i][j] = -iou[i][j];
    }
  const auto assignment = hungarian(cost);
  for (size_t i = 0; i < pm.size(); ++i)
    if (assignment[i] >= 0 && iou[i][assignment[i]] > iou_threshold) ++out.true_positives;
  out.false_positives = int(pm.size()) - out.true_positives;
  out.false_negatives = int(tm.size()) - out.true_positives;
  return out;
}

double lane_f1(const LaneMatch& t) {
  const double tp = t.true_positives;
  const double precision = (tp + t.false_positives) > 0 ? tp / (tp + t.false_positives) : 1.0;
  const double recall = (tp + t.false_negatives) > 0 ? tp / (tp + t.false_negatives) : 1.0;
  return precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0.0;
}

}  // namespace toi::prep
