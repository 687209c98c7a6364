#include "infer/camera_motion.h"

#include <algorithm>

#include "core/progress.h"
#include "prep/ego_motion.h"

namespace toi::infer {

std::vector<track::CameraMotion> background_motions(FrameSource& frames, const std::vector<data::Detection>& detections,
                                                    const prep::EgoMotionConfig& config, bool progress) {
  const int n = frames.drive.num_frames;
  std::vector<std::vector<data::Box>> boxes(static_cast<size_t>(std::max(n, 0)));
  for (const auto& d : detections)
    if (d.frame >= 0 && d.frame < n) boxes[static_cast<size_t>(d.frame)].push_back(d.box);
  std::vector<track::CameraMotion> motions(boxes.size());
  prep::BackgroundMotion estimator(config);
  ProgressBar bar("camera motion " + frames.drive.id, n, "frames", progress);
  frames.rewind();
  for (int f = 0; f < n; ++f) {
    if (const auto m = estimator.push(frames.read(f), boxes[static_cast<size_t>(f)])) {
      const cv::Matx23d& a = *m;
      motions[static_cast<size_t>(f)] = {a(0, 0), a(0, 1), a(0, 2), a(1, 0), a(1, 1), a(1, 2)};
    }
    bar.advance();
  }
  bar.finish();
  frames.rewind();
  return motions;
}

double focal_or_kitti(double focal_px, int image_width) {
  constexpr double kKittiFocal = 721.5377, kKittiWidth = 1242;
  return focal_px > 0 ? focal_px : kKittiFocal * image_width / kKittiWidth;
}

std::vector<track::CameraMotion> yaw_motions(const std::vector<double>& yaw_rate_deg_s, double fps, double focal_px) {
  std::vector<track::CameraMotion> motions;
  motions.reserve(yaw_rate_deg_s.size());
  for (size_t f = 0; f < yaw_rate_deg_s.size(); ++f)
    motions.push_back(f == 0 ? track::CameraMotion{} : track::yaw_motion(yaw_rate_deg_s[f], fps, focal_px));
  return motions;
}

}  // namespace toi::infer
