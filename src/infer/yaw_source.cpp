#include "infer/yaw_source.h"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "core/error.h"
#include "core/fs.h"
#include "core/progress.h"
#include "core/text.h"
#include "data/parsers.h"
#include "prep/ego_motion.h"

namespace toi::infer {
namespace fs = std::filesystem;

namespace {

void check_count(const std::vector<double>& yaw, int frames, const std::string& origin) {
  if (static_cast<int>(yaw.size()) < frames)
    throw Error(origin, 0,
                "has " + std::to_string(yaw.size()) + " yaw rates for " + std::to_string(frames) +
                    " frames (expected one per frame)");
}

// --oxts DIR: DIR/data/%010d.txt (an oxts folder) or DIR/oxts/data (a drive folder).
std::vector<double> oxts_yaw(const std::string& dir, int frames) {
  std::error_code ec;
  fs::path data_dir = fs::path(dir) / "oxts" / "data";
  if (!fs::is_directory(data_dir, ec)) data_dir = fs::path(dir) / "data";
  if (!fs::is_directory(data_dir, ec))
    throw Error(dir, 0, "expected a KITTI oxts folder (with data/%010d.txt) or a drive folder with oxts/data");
  std::vector<double> yaw;
  for (const auto& r : data::read_oxts_records(data_dir.string())) yaw.push_back(r.yaw_rate_deg_s());
  check_count(yaw, frames, dir);
  return yaw;
}

data::CameraIntrinsics intrinsics(const YawRequest& request, const FrameSource& frames) {
  if (!request.calib_file.empty() && request.focal_px > 0)
    throw Error("--calib and --focal both give the camera: give one");
  if (!request.calib_file.empty())
    return data::parse_kitti_calibration(read_file(request.calib_file), request.calib_file);
  const double cx = 0.5 * frames.drive.image_width, cy = 0.5 * frames.drive.image_height;
  if (request.focal_px > 0) return data::CameraIntrinsics{request.focal_px, request.focal_px, cx, cy};
  if (!frames.is_video()) {
    const fs::path date_calib = fs::path(frames.drive.raw_dir).lexically_normal().parent_path() / "calib_cam_to_cam.txt";
    if (file_exists(date_calib.string()))
      return data::parse_kitti_calibration(read_file(date_calib.string()), date_calib.string());
  }
  throw Error("--yaw-from-video needs the camera intrinsics: --calib calib_cam_to_cam.txt (KITTI) or --focal PX");
}

std::vector<double> video_yaw(const YawRequest& request, FrameSource& frames, const BoxesFile& boxes,
                              const prep::EgoMotionConfig& ego, bool progress) {
  prep::YawFromVideo estimator(intrinsics(request, frames), frames.fps, ego);
  std::vector<prep::YawMeasurement> pairs;
  ProgressBar bar("yaw from video " + frames.drive.id, frames.drive.num_frames, "frames", progress);
  frames.rewind();
  for (int f = 0; f < frames.drive.num_frames; ++f) {
    std::vector<data::Box> objects;
    for (const auto& o : boxes.at(f)) objects.push_back(o.box);
    pairs.push_back(estimator.push(frames.read(f), objects));
    bar.advance();
  }
  bar.finish();
  frames.rewind();
  int estimated = 0;
  for (const auto& p : pairs) estimated += p.yaw_rate_deg_s.has_value();
  spdlog::info("yaw from video: {} of {} frame pairs estimated, the rest interpolated", estimated,
               frames.drive.num_frames - 1);
  return prep::smooth_yaw_rates(pairs, ego.smooth_frames);
}

}  // namespace

YawRates resolve_yaw_rates(const YawRequest& request, FrameSource& frames, const BoxesFile& boxes,
                           const prep::EgoMotionConfig& ego, double beta_deg_s, bool progress) {
  const int given = !request.oxts_dir.empty() + !request.csv.empty() + request.from_video;
  if (given > 1) throw Error("give the yaw rate one way: --oxts, --yaw-csv or --yaw-from-video");
  if (!request.from_video && (!request.calib_file.empty() || request.focal_px > 0))
    throw Error("--calib and --focal are the camera of --yaw-from-video: add --yaw-from-video or drop them");
  const int n = frames.drive.num_frames;
  YawRates out;
  if (!request.oxts_dir.empty()) {
    out = {oxts_yaw(request.oxts_dir, n), "oxts " + request.oxts_dir};
  } else if (!request.csv.empty()) {
    out = {data::parse_yaw_csv(read_file(request.csv), request.csv), "csv " + request.csv};
    check_count(out.deg_s, n, request.csv);
  } else if (request.from_video) {
    out = {video_yaw(request, frames, boxes, ego, progress), "video"};
    if (frames.has_oxts) {
      const auto a = prep::compare_yaw_rates(out.deg_s, frames.drive.yaw_rate_deg_s, beta_deg_s);
      out.compared_frames = a.frames;
      out.mean_abs_error_deg_s = a.mean_abs_error_deg_s;
      out.intention_agreement = a.intention_agreement;
      spdlog::info("yaw from video against the drive's OXTS: mean |error| {:.2f} deg/s, intention (beta {}) "
                   "agrees on {:.1f} % of {} frames",
                   a.mean_abs_error_deg_s, beta_deg_s, 100 * a.intention_agreement, a.frames);
    }
  } else if (frames.has_oxts) {
    out = {frames.drive.yaw_rate_deg_s, "drive oxts"};
  } else {
    spdlog::warn("{}: no yaw rate (no oxts/data, --oxts, --yaw-csv or --yaw-from-video): E = 0 (straight) at "
                 "every frame",
                 frames.is_video() ? frames.video_path() : frames.drive.raw_dir);
    out = {std::vector<double>(n, 0.0), "none"};
  }
  out.deg_s.resize(n);
  return out;
}

}  // namespace toi::infer
