#pragma once
// The ego yaw rate E of every frame `toi predict` scores (the paper's driver-intention input),
// from the first of:
//   --oxts DIR          KITTI OXTS records (DIR = an oxts folder holding data/, or a drive folder)
//   --yaw-csv FILE      `frame,yaw_rate_deg_s` a line (data::parse_yaw_csv)
//   --yaw-from-video    estimated from the frames themselves (prep/ego_motion.h) with the camera
//                       intrinsics of --calib FILE (KITTI calib_cam_to_cam.txt, P_rect_02), or
//                       --focal PX (principal point at the image centre), or, for a KITTI drive
//                       folder, the calib_cam_to_cam.txt of its date folder
//   the drive folder's own oxts/data
//   else 0 (straight) at every frame, with a warning.
// Giving more than one of the first three is an error.
#include <string>
#include <vector>

#include "infer/boxes_file.h"
#include "infer/frame_source.h"
#include "prep/config.h"

namespace toi::infer {

struct YawRequest {
  std::string oxts_dir;     // --oxts
  std::string csv;          // --yaw-csv
  bool from_video = false;  // --yaw-from-video
  std::string calib_file;   // --calib (for from_video)
  double focal_px = 0;      // --focal (for from_video; 0: unset)
};

struct YawRates {
  std::vector<double> deg_s;  // one per frame of the source, deg/s, + = turning left
  std::string source;         // "oxts DIR" | "csv FILE" | "video" | "drive oxts" | "none"
  // --yaw-from-video on a KITTI folder with oxts/data: the estimate against those records
  // (beta = model.beta); frames = 0 otherwise.
  int compared_frames = 0;
  double mean_abs_error_deg_s = 0, intention_agreement = 0;
};

// The yaw rates of `frames` (drive.num_frames of them). from_video decodes the source once
// (then rewinds it) and masks the objects of `boxes`. Throws toi::Error naming the file on a
// record count below the frame count, a bad calibration, or conflicting options.
YawRates resolve_yaw_rates(const YawRequest& request, FrameSource& frames, const BoxesFile& boxes,
                           const prep::EgoMotionConfig& ego, double beta_deg_s, bool progress);

}  // namespace toi::infer
