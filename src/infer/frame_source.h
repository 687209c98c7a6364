#pragma once
// The frames `toi predict` reads for one drive: a KITTI raw drive folder (image_02/data PNGs,
// drive_folder.h) or a video file (anything OpenCV's FFmpeg backend decodes: MP4, AVI, MKV).
// Frame index = the decoded frame number from 0, the same numbering as the PNGs, so boxes
// files number frames alike whichever source they come with.
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <memory>
#include <string>

#include "data/types.h"

namespace toi::infer {

class FrameSource {
 public:
  // A KITTI raw drive folder (open_drive_folder: its OXTS yaw rates when it has oxts/data).
  static FrameSource open_folder(const std::string& drive_dir);
  // A video file: decoded once here to count its frames and check they all have one size.
  // Drive id: the _drive_XXXX of the file name, else the file's stem. No yaw rates (zeros).
  // Throws toi::Error naming the file when it cannot be opened or has no frame.
  static FrameSource open_video(const std::string& path);

  // id, raw_dir (folder sources), num_frames, image_width/height; yaw_rate_deg_s one a frame.
  data::Drive drive;
  bool has_oxts = false;     // the yaw rates came from the folder's oxts/data
  double fps = 10;           // video: its frame rate (10 when the file does not say); KITTI: 10
  bool is_video() const { return !video_path_.empty(); }
  const std::string& video_path() const { return video_path_; }

  // Frame `frame` as [H, W] CV_8UC3 RGB. A video is read in order: `frame` must be the next one
  // (0 after rewind()). Throws toi::Error naming the PNG or the video and frame.
  cv::Mat read(int frame);
  void rewind();

 private:
  std::string video_path_;
  std::unique_ptr<cv::VideoCapture> capture_;  // opened by the first read()
  int next_frame_ = 0;
};

}  // namespace toi::infer
