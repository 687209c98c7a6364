#include "prep/ego_motion.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace toi::prep {

namespace {

constexpr double kRadToDeg = 57.29577951308232;

// 255 everywhere except the object boxes grown by `margin` (CV_8U, the frame's size).
cv::Mat background_mask(cv::Size size, const std::vector<data::Box>& objects, double margin) {
  cv::Mat mask(size, CV_8U, cv::Scalar(255));
  for (const auto& b : objects) {
    const int x1 = std::max(0, static_cast<int>(std::floor(b.x1 - margin)));
    const int y1 = std::max(0, static_cast<int>(std::floor(b.y1 - margin)));
    const int x2 = std::min(size.width, static_cast<int>(std::ceil(b.x2 + margin)));
    const int y2 = std::min(size.height, static_cast<int>(std::ceil(b.y2 + margin)));
    if (x2 > x1 && y2 > y1) mask(cv::Rect(x1, y1, x2 - x1, y2 - y1)).setTo(0);
  }
  return mask;
}

// Corners of `from` tracked into `to` and back: the pairs whose round trip closes within
// `max_error` pixels.
void track_corners(const cv::Mat& from, const cv::Mat& to, const cv::Mat& mask, const EgoMotionConfig& c,
                   std::vector<cv::Point2f>& p0, std::vector<cv::Point2f>& p1) {
  std::vector<cv::Point2f> corners, forward, back;
  cv::goodFeaturesToTrack(from, corners, c.max_corners, c.corner_quality, c.min_distance_px, mask);
  p0.clear();
  p1.clear();
  if (corners.size() < 8) return;
  std::vector<uchar> ok_f, ok_b;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(from, to, corners, forward, ok_f, err);
  cv::calcOpticalFlowPyrLK(to, from, forward, back, ok_b, err);
  for (size_t i = 0; i < corners.size(); ++i) {
    if (!ok_f[i] || !ok_b[i]) continue;
    const cv::Point2f d = back[i] - corners[i];
    if (std::hypot(d.x, d.y) > c.forward_backward_px) continue;
    p0.push_back(corners[i]);
    p1.push_back(forward[i]);
  }
}

double median_motion(const std::vector<cv::Point2f>& p0, const std::vector<cv::Point2f>& p1) {
  std::vector<double> d(p0.size());
  for (size_t i = 0; i < p0.size(); ++i) d[i] = std::hypot(p1[i].x - p0[i].x, p1[i].y - p0[i].y);
  auto mid = d.begin() + static_cast<long>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return d.empty() ? 0 : *mid;
}

}  // namespace

YawFromVideo::YawFromVideo(const data::CameraIntrinsics& camera, double fps, const EgoMotionConfig& config)
    : fps_(fps), config_(config) {
  if (!(camera.fx > 0) || !(camera.fy > 0))
    throw Error("yaw from video: the focal length must be positive (got fx " + std::to_string(camera.fx) + ")");
  if (!(fps > 0)) throw Error("yaw from video: the frame rate must be positive (got " + std::to_string(fps) + ")");
  camera_ = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
}

YawMeasurement YawFromVideo::push(const cv::Mat& rgb, const std::vector<data::Box>& objects) {
  if (rgb.empty() || rgb.type() != CV_8UC3) throw Error("yaw from video: expected a CV_8UC3 RGB frame");
  cv::Mat gray;
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  YawMeasurement m;
  if (!previous_gray_.empty()) {
    if (gray.size() != previous_gray_.size()) throw Error("yaw from video: the frame size changed within the video");
    std::vector<cv::Point2f> p0, p1;
    track_corners(previous_gray_, gray, previous_mask_, config_, p0, p1);
    m.corners = static_cast<int>(p0.size());
    m.median_motion_px = median_motion(p0, p1);
    if (m.corners >= config_.min_inliers && m.median_motion_px < config_.still_px) {
      m.yaw_rate_deg_s = 0.0;
    } else if (m.corners >= config_.min_inliers) {
      cv::Mat inliers, rotation, translation;
      const double threshold = config_.ransac_px + config_.ransac_per_motion * m.median_motion_px;
      const cv::Mat essential = cv::findEssentialMat(p0, p1, camera_, cv::RANSAC, 0.999, threshold, inliers);
      if (essential.rows == 3 && essential.cols == 3) {
        m.inliers = cv::recoverPose(essential, p0, p1, camera_, rotation, translation, inliers);
        if (m.inliers >= config_.min_inliers) {
          const double theta = std::atan2(rotation.at<double>(0, 2), rotation.at<double>(2, 2));
          m.yaw_rate_deg_s = theta * fps_ * kRadToDeg;
        }
      }
    }
  }
  previous_gray_ = gray;
  previous_mask_ = background_mask(gray.size(), objects, config_.object_margin_px);
  return m;
}

std::optional<cv::Matx23d> BackgroundMotion::push(const cv::Mat& rgb, const std::vector<data::Box>& objects) {
  if (rgb.empty() || rgb.type() != CV_8UC3) throw Error("camera motion: expected a CV_8UC3 RGB frame");
  cv::Mat gray;
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  std::optional<cv::Matx23d> motion;
  if (!previous_gray_.empty() && gray.size() == previous_gray_.size()) {
    std::vector<cv::Point2f> p0, p1;
    track_corners(previous_gray_, gray, previous_mask_, config_, p0, p1);
    if (static_cast<int>(p0.size()) >= config_.min_inliers) {
      const double threshold = config_.ransac_px + config_.ransac_per_motion * median_motion(p0, p1);
      std::vector<uchar> inliers;
      const cv::Mat a = cv::estimateAffinePartial2D(p0, p1, inliers, cv::RANSAC, std::max(threshold, 1.0));
      const int kept = static_cast<int>(std::count(inliers.begin(), inliers.end(), uchar{1}));
      if (!a.empty() && kept >= config_.min_inliers) {
        const cv::Matx23d m(a);
        const double scale = std::sqrt(std::fabs(m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0)));
        if (scale > 0.8 && scale < 1.25) motion = m;
      }
    }
  }
  previous_gray_ = gray;
  previous_mask_ = background_mask(gray.size(), objects, config_.object_margin_px);
  return motion;
}

std::vector<double> smooth_yaw_rates(const std::vector<YawMeasurement>& measurements, int smooth_frames) {
  const int n = static_cast<int>(measurements.size());
  std::vector<int> known;
  for (int t = 1; t < n; ++t)
    if (measurements[t].yaw_rate_deg_s) known.push_back(t);
  if (n == 1) return {0.0};
  if (known.empty())
    throw Error("yaw from video: no frame pair gave an estimate (too few background corners): give the yaw "
                "rate with --oxts or --yaw-csv instead");
  // Fill: linear between known pairs, held outside; frame 0 = frame 1.
  std::vector<double> raw(n);
  for (int t = 0; t < n; ++t) {
    const int at = std::max(t, 1);
    auto hi = std::lower_bound(known.begin(), known.end(), at);
    if (hi == known.end()) raw[t] = *measurements[known.back()].yaw_rate_deg_s;
    else if (*hi == at || hi == known.begin()) raw[t] = *measurements[*hi].yaw_rate_deg_s;
    else {
      const int a = *(hi - 1), b = *hi;
      const double w = double(at - a) / (b - a);
      raw[t] = (1 - w) * *measurements[a].yaw_rate_deg_s + w * *measurements[b].yaw_rate_deg_s;
    }
  }
  // Pair (t-1, t) measures the rate at t - 1/2: frame t takes the mean of its two pairs.
  std::vector<double> centred(n);
  for (int t = 0; t < n; ++t) centred[t] = t + 1 < n ? 0.5 * (raw[t] + raw[t + 1]) : raw[t];
  raw = centred;
  const int half = std::max(0, (smooth_frames - 1) / 2);
  std::vector<double> out(n);
  for (int t = 0; t < n; ++t) {
    const int lo = std::max(0, t - half), hi = std::min(n - 1, t + half);
    double sum = 0;
    for (int k = lo; k <= hi; ++k) sum += raw[k];
    out[t] = sum / (hi - lo + 1);
  }
  return out;
}

int intention_class(double yaw_rate_deg_s, double beta) {
  return yaw_rate_deg_s > beta ? 1 : yaw_rate_deg_s < -beta ? -1 : 0;
}

YawAgreement compare_yaw_rates(const std::vector<double>& estimate, const std::vector<double>& truth, double beta) {
  if (estimate.size() != truth.size())
    throw Error("compare_yaw_rates: " + std::to_string(estimate.size()) + " estimates for " +
                std::to_string(truth.size()) + " reference frames");
  YawAgreement a;
  a.frames = static_cast<int>(truth.size());
  int same = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    a.mean_abs_error_deg_s += std::fabs(estimate[i] - truth[i]);
    same += intention_class(estimate[i], beta) == intention_class(truth[i], beta);
  }
  if (a.frames > 0) {
    a.mean_abs_error_deg_s /= a.frames;
    a.intention_agreement = double(same) / a.frames;
  }
  return a;
}

}  // namespace toi::prep
