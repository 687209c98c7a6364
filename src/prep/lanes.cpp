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

constexpr int kTrackRows = 32;  // a detected lane is kept as x at these rows (bottom to ROI top)

// Pixels of the work image that one metre across the road spans at work row y (flat road).
struct Perspective {
  double width, height, horizon, metre_at_bottom;
  double px_per_m(double y) const {
    const double t = (y / height - horizon) / (1 - horizon);
    return std::max(0.02, t) * metre_at_bottom * width;
  }
};

struct Segment {
  cv::Point2f a, b;  // a.y < b.y
  float length() const { return float(cv::norm(b - a)); }
  float slope() const { return (b.x - a.x) / (b.y - a.y); }  // dx/dy
};

// A marking's centre on one row: x (sub-pixel), its row and its width (weight).
struct MarkPoint {
  float x, y, weight;
};

// Weighted least squares x = c0 + c1 y + c2 y^2 over the points (y centred at y0 for
// conditioning); degree 1 when their span is short.
struct Fit {
  std::array<double, 3> c{0, 0, 0};
  double y0 = 0;
  double x(double y) const { const double t = y - y0; return c[0] + c[1] * t + c[2] * t * t; }
  double slope(double y) const { return c[1] + 2 * c[2] * (y - y0); }
};
Fit fit_points(const std::vector<MarkPoint>& pts, double min_span_for_quadratic, double y0) {
  double ymin = 1e9, ymax = -1e9;
  for (const auto& p : pts) { ymin = std::min<double>(ymin, p.y); ymax = std::max<double>(ymax, p.y); }
  const int degree = (ymax - ymin) >= min_span_for_quadratic ? 2 : 1;
  cv::Mat A(int(pts.size()), degree + 1, CV_64F), bvec(int(pts.size()), 1, CV_64F);
  for (int i = 0; i < A.rows; ++i) {
    const double w = std::sqrt(pts[i].weight), t = pts[i].y - y0;
    for (int d = 0; d <= degree; ++d) A.at<double>(i, d) = w * std::pow(t, d);
    bvec.at<double>(i) = w * pts[i].x;
  }
  cv::Mat c;
  cv::solve(A, bvec, c, cv::DECOMP_SVD);
  Fit out;
  out.y0 = y0;
  for (int d = 0; d <= degree; ++d) out.c[d] = c.at<double>(d);
  return out;
}

struct Track {
  std::vector<float> xs;  // x at kTrackRows rows (NaN outside the lane)
  double support = 0;     // rows with marking points
};

// The work image's geometry: its size, the region of interest's top row and the perspective.
struct WorkView {
  int W = 0, H = 0, top = 0;
  Perspective view;
  // The work row of track row r (0 = bottom row, kTrackRows - 1 = the ROI's top).
  float track_y(int r) const { return float(H - 1 - (H - 1 - top) * double(r) / (kTrackRows - 1)); }
};

// Marking cue, row by row: a pixel brighter than the road ridge_offset_m to its left AND to
// its right (a curb, brighter than the road but not than the sidewalk, fails; so do wide
// bright areas), white or yellow; each run of such pixels no wider than max_marking_m gives
// one centre point. Stop lines and zebra bars across the road have no bright-dark-bright
// profile along a row, and are not found. `centres`: [H, W] CV_8UC1, 255 at each centre.
std::vector<MarkPoint> marking_points(const cv::Mat& frame, const WorkView& wv, const LaneDetectorConfig& dc,
                                      cv::Mat& centres) {
  cv::Mat hsv, gray;
  cv::cvtColor(frame, hsv, cv::COLOR_RGB2HSV);
  cv::cvtColor(frame, gray, cv::COLOR_RGB2GRAY);
  const int W = wv.W, H = wv.H;
  centres = cv::Mat::zeros(H, W, CV_8UC1);
  std::vector<MarkPoint> points;
  for (int y = wv.top; y < H; ++y) {
    const double ppm = wv.view.px_per_m(y);
    const int d = std::max(2, int(std::lround(dc.ridge_offset_m * ppm)));
    const double max_run = dc.max_marking_m * ppm + 2;
    const uint8_t* g = gray.ptr<uint8_t>(y);
    const cv::Vec3b* c = hsv.ptr<cv::Vec3b>(y);
    int run_start = -1;
    double run_sum = 0, run_w = 0;
    for (int x = 0; x <= W; ++x) {
      bool mark = false;
      double strength = 0;
      if (x >= d && x < W - d) {
        const int left = int(g[x]) - g[x - d], right = int(g[x]) - g[x + d];
        const int r = std::min(left, right);
        const bool white = c[x][2] >= dc.white_min_value && c[x][1] <= dc.white_max_saturation;
        const bool yellow = c[x][0] >= 15 && c[x][0] <= 35 && c[x][1] >= 80 && c[x][2] >= 110;
        mark = r >= dc.ridge_min_contrast && r >= dc.ridge_symmetry * std::max(left, right) && (white || yellow);
        strength = r;
      }
      if (mark) {
        if (run_start < 0) { run_start = x; run_sum = run_w = 0; }
        run_sum += strength * x;
        run_w += strength;
      } else if (run_start >= 0) {
        if (x - run_start <= max_run) {
          const float cx = float(run_sum / run_w);
          points.push_back({cx, float(y), float(x - run_start)});
          centres.at<uint8_t>(y, std::clamp(int(std::lround(cx)), 0, W - 1)) = 255;
        }
        run_start = -1;
      }
    }
  }
  return points;
}

// Steep enough Hough segments of the centre points, longest first.
std::vector<Segment> hough_segments(const cv::Mat& centres, const LaneDetectorConfig& dc) {
  std::vector<cv::Vec4i> lines;
  cv::HoughLinesP(centres, lines, 1, CV_PI / 180, dc.hough_threshold, dc.hough_min_length, dc.hough_max_gap);
  std::vector<Segment> segments;
  for (const auto& l : lines) {
    cv::Point2f a{float(l[0]), float(l[1])}, b{float(l[2]), float(l[3])};
    if (a.y > b.y) std::swap(a, b);
    const float dx = b.x - a.x, dy = b.y - a.y;
    if (dy < 1e-3f || std::abs(dy / (dx == 0 ? 1e-6f : dx)) < dc.min_abs_slope) continue;
    segments.push_back({a, b});
  }
  std::sort(segments.begin(), segments.end(), [](auto& s, auto& t) { return s.length() > t.length(); });
  return segments;
}

// Grouping: a segment joins the group whose line passes nearest its midpoint, within
// group_distance_m (perspective-scaled), with a similar direction. Returns the linear fits of
// the groups with enough support.
std::vector<Fit> group_segments(const std::vector<Segment>& segments, const WorkView& wv, const LaneDetectorConfig& dc) {
  struct Group {
    Fit line;  // linear, from the member segments
    double support = 0;
    std::vector<MarkPoint> ends;
  };
  std::vector<Group> groups;
  for (const auto& s : segments) {
    const cv::Point2f mid = (s.a + s.b) * 0.5f;
    const double tol = dc.group_distance_m * wv.view.px_per_m(mid.y);
    int best = -1;
    double best_d = tol;
    for (size_t k = 0; k < groups.size(); ++k) {
      const double dist = std::abs(groups[k].line.x(mid.y) - mid.x);
      if (dist < best_d && std::abs(groups[k].line.slope(mid.y) - s.slope()) < 0.6) { best_d = dist; best = int(k); }
    }
    if (best < 0) {
      groups.emplace_back();
      best = int(groups.size()) - 1;
    }
    Group& g = groups[size_t(best)];
    g.ends.push_back({s.a.x, s.a.y, s.length()});
    g.ends.push_back({s.b.x, s.b.y, s.length()});
    g.support += s.length();
    g.line = fit_points(g.ends, 1e9, wv.H);
  }
  std::vector<Fit> fits;
  for (const auto& g : groups)
    if (g.support >= dc.min_group_support) fits.push_back(g.line);
  return fits;
}

// All groups at once: every marking point goes to the group whose line passes nearest it
// (within group_distance_m; dashes Hough missed included, and near the vanishing point a point
// is not shared by two converging lanes); each group then fits x(y) (quadratic when long
// enough), three times with a tightening tolerance. Returns each fit's member points.
std::vector<std::vector<MarkPoint>> refit_groups(std::vector<Fit>& fits, const std::vector<MarkPoint>& points,
                                                 const WorkView& wv, const LaneDetectorConfig& dc) {
  const int H = wv.H;
  std::vector<std::vector<MarkPoint>> members(fits.size());
  for (int pass = 0; pass < 3; ++pass) {
    const double scale = pass == 0 ? 1.0 : 0.6;
    for (auto& m : members) m.clear();
    for (const auto& p : points) {
      int best = -1;
      double best_d = scale * dc.group_distance_m * wv.view.px_per_m(p.y);
      for (size_t k = 0; k < fits.size(); ++k) {
        const double dist = std::abs(fits[k].x(p.y) - p.x);
        if (dist < best_d) { best_d = dist; best = int(k); }
      }
      if (best >= 0) members[size_t(best)].push_back(p);
    }
    for (size_t k = 0; k < fits.size(); ++k) {
      const auto& near = members[k];
      if (near.size() < 3) continue;
      Fit fit = fit_points(near, 0.4 * (H - wv.top), H);
      // Gentle curves only: a quadratic whose direction turns over the lane's extent (a hook
      // at one end) has picked up something else; keep the straight line instead.
      if (fit.c[2] != 0) {
        double ymin = H;
        for (const auto& p : near) ymin = std::min<double>(ymin, p.y);
        const double s0 = fit.slope(ymin), s1 = fit.slope(H - 1);
        if (s0 * s1 < 0 && std::max(std::abs(s0), std::abs(s1)) > dc.max_turn_slope) fit = fit_points(near, 1e9, H);
      }
      fits[k] = fit;
    }
  }
  return members;
}

// The fits with enough rows and extent, sampled at the fixed track rows.
std::vector<Track> lane_tracks(const std::vector<Fit>& fits, const std::vector<std::vector<MarkPoint>>& members,
                               const WorkView& wv, const LaneDetectorConfig& dc) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Track> tracks;
  for (size_t k = 0; k < fits.size(); ++k) {
    const auto& near = members[k];
    const Fit& fit = fits[k];
    if (near.size() < 3) continue;
    std::vector<int> rows;
    for (const auto& p : near) rows.push_back(int(p.y));
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    if (int(rows.size()) < dc.min_rows) continue;
    const float ymin = float(rows.front()), ymax = float(rows.back());
    if (ymax - ymin < dc.min_span * (wv.H - wv.top)) continue;  // short blobs: zebra stripes, arrows
    Track t{std::vector<float>(kTrackRows, nan), double(rows.size())};
    int n = 0;
    for (int r = 0; r < kTrackRows; ++r) {
      const float y = wv.track_y(r);
      if (y < ymin - 1) break;
      const float x = float(fit.x(y));
      if (x < 0 || x > wv.W - 1) continue;  // lanes leave the image at its sides
      t.xs[r] = x;
      ++n;
    }
    if (n >= 3) tracks.push_back(t);
  }
  return tracks;
}

// Merges tracks that describe one marking (double lines, both edges, split dashes): mean gap
// over their common rows below merge_distance_m. Sorts by support, strongest first.
void merge_tracks(std::vector<Track>& tracks, const WorkView& wv, const LaneDetectorConfig& dc) {
  auto mean_gap_m = [&](const Track& p, const Track& q) {
    double sum = 0;
    int n = 0;
    for (int r = 0; r < kTrackRows; ++r)
      if (!std::isnan(p.xs[r]) && !std::isnan(q.xs[r])) {
        sum += std::abs(p.xs[r] - q.xs[r]) / wv.view.px_per_m(wv.track_y(r));
        ++n;
      }
    return n >= 2 ? sum / n : 1e9;
  };
  std::sort(tracks.begin(), tracks.end(), [](auto& a, auto& b) { return a.support > b.support; });
  for (size_t i = 0; i < tracks.size(); ++i)
    for (size_t j = i + 1; j < tracks.size();) {
      if (mean_gap_m(tracks[i], tracks[j]) < dc.merge_distance_m) {
        const double wi = tracks[i].support, wj = tracks[j].support;
        for (int r = 0; r < kTrackRows; ++r) {
          float& xi = tracks[i].xs[r];
          const float xj = tracks[j].xs[r];
          if (std::isnan(xi)) xi = xj;
          else if (!std::isnan(xj)) xi = float((wi * xi + wj * xj) / (wi + wj));
        }
        tracks[i].support += wj;
        tracks.erase(tracks.begin() + long(j));
      } else {
        ++j;
      }
    }
}

// Up to two lanes each side of the ego (the image centre), nearest first, as CULane: left
// ones, then right ones.
std::vector<Track> nearest_each_side(const std::vector<Track>& tracks, const WorkView& wv) {
  auto bottom_x = [&](const Track& t) {
    for (int r = 0; r < kTrackRows; ++r)
      if (!std::isnan(t.xs[r])) {
        // extrapolate to the bottom row along the lane's lowest two rows
        int r2 = r + 1;
        while (r2 < kTrackRows && std::isnan(t.xs[r2])) ++r2;
        if (r2 >= kTrackRows) return double(t.xs[r]);
        const double slope = (t.xs[r2] - t.xs[r]) / (wv.track_y(r2) - wv.track_y(r));
        return t.xs[r] + slope * (wv.track_y(0) - wv.track_y(r));
      }
    return 0.0;
  };
  std::vector<std::pair<double, Track>> left, right;
  for (const auto& t : tracks) {
    const double bx = bottom_x(t) - 0.5 * wv.W;
    (bx < 0 ? left : right).push_back({std::abs(bx), t});
  }
  auto nearest = [](auto& v) {
    std::sort(v.begin(), v.end(), [](auto& a, auto& b) { return a.first < b.first; });
    if (v.size() > 2) v.resize(2);
  };
  nearest(left);
  nearest(right);
  std::vector<Track> out;
  for (auto& [d, t] : left) out.push_back(t);
  for (auto& [d, t] : right) out.push_back(t);
  return out;
}

// Temporal smoothing: each lane (normalised polyline) is matched to the nearest lane of the
// previous frame and blended with it.
std::vector<Polyline> smoothed_lanes(const std::vector<Track>& tracks, std::vector<Polyline> prev, const WorkView& wv,
                                     const LaneDetectorConfig& dc) {
  std::vector<Polyline> lanes;
  for (const auto& t : tracks) {
    Polyline lane;
    for (int r = 0; r < kTrackRows; ++r)
      if (!std::isnan(t.xs[r])) lane.emplace_back(t.xs[r] / wv.W, wv.track_y(r) / wv.H);
    if (dc.smoothing > 0) {
      int best = -1;
      double best_d = 0.5 * dc.metre_at_bottom;  // half a metre at the bottom row
      for (size_t p = 0; p < prev.size(); ++p) {
        const Polyline old = sorted_by_y(prev[p]);
        double sum = 0;
        for (const auto& pt : lane)
          sum += std::abs(pt.x - x_at(old, pt.y)) / std::max(0.05, (pt.y - dc.horizon) / (1 - dc.horizon));
        const double dist = sum / double(lane.size());
        if (dist < best_d) { best_d = dist; best = int(p); }
      }
      if (best >= 0) {
        const Polyline old = sorted_by_y(prev[size_t(best)]);
        for (auto& pt : lane)
          if (pt.y >= old.front().y - 1e-6f && pt.y <= old.back().y + 1e-6f)
            pt.x = float(dc.smoothing * x_at(old, pt.y) + (1 - dc.smoothing) * pt.x);
        prev.erase(prev.begin() + best);
      }
    }
    lanes.push_back(lane);
  }
  return lanes;
}

}  // namespace

LaneDetector::LaneDetector(const LaneConfig& config) : config_(config) {}

void LaneDetector::reset() { previous_.clear(); }

FrameLanes LaneDetector::detect(const cv::Mat& frame_rgb) {
  const auto& dc = config_.detector;
  WorkView wv;
  wv.W = dc.work_width;
  wv.H = dc.work_height;
  wv.top = std::clamp(int(dc.roi_top * wv.H), int(dc.horizon * wv.H) + 2, wv.H - 2);
  wv.view = Perspective{double(wv.W), double(wv.H), dc.horizon, dc.metre_at_bottom};
  cv::Mat frame, centres;
  cv::resize(frame_rgb, frame, cv::Size(wv.W, wv.H), 0, 0, cv::INTER_AREA);  // [H, W] RGB work image

  const std::vector<MarkPoint> points = marking_points(frame, wv, dc, centres);
  std::vector<Fit> fits = group_segments(hough_segments(centres, dc), wv, dc);
  const auto members = refit_groups(fits, points, wv, dc);
  std::vector<Track> tracks = lane_tracks(fits, members, wv, dc);
  merge_tracks(tracks, wv, dc);
  const std::vector<Polyline> lanes = smoothed_lanes(nearest_each_side(tracks, wv), previous_, wv, dc);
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
