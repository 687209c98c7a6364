#include "infer/frame_source.h"

#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "core/error.h"
#include "core/fs.h"
#include "infer/boxes_file.h"
#include "infer/drive_folder.h"
#include "prep/flow.h"

namespace toi::infer {
namespace fs = std::filesystem;

namespace {

cv::VideoCapture open_capture(const std::string& path) {
  if (!file_exists(path)) throw Error(path, 0, "video file not found");
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  if (!capture.isOpened())
    throw Error(path, 0, "OpenCV cannot open this video (expected a file FFmpeg decodes: MP4, AVI, MKV)");
  return capture;
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

FrameSource FrameSource::open_folder(const std::string& drive_dir) {
  FrameSource s;
  s.drive = open_drive_folder(drive_dir, &s.has_oxts);
  return s;
}

FrameSource FrameSource::open_video(const std::string& path) {
  FrameSource s;
  s.video_path_ = path;
  cv::VideoCapture capture = open_capture(path);
  const double fps = capture.get(cv::CAP_PROP_FPS);
  if (fps > 0 && fps < 1000) s.fps = fps;
  cv::Mat frame;
  int n = 0;
  while (capture.read(frame)) {
    if (n == 0) {
      s.drive.image_width = frame.cols;
      s.drive.image_height = frame.rows;
    } else if (frame.cols != s.drive.image_width || frame.rows != s.drive.image_height) {
      throw Error(path, 0,
                  "frame " + std::to_string(n) + " is " + size_text(frame.cols, frame.rows) + ", frame 0 is " +
                      size_text(s.drive.image_width, s.drive.image_height) + " (expected one size)");
    }
    ++n;
  }
  if (n == 0) throw Error(path, 0, "the video has no frame OpenCV can decode");
  s.drive.num_frames = n;
  s.drive.id = drive_id_of_folder(fs::path(path).stem().string());
  if (s.drive.id.empty()) s.drive.id = fs::path(path).stem().string();
  s.drive.yaw_rate_deg_s.assign(n, 0.0);
  return s;
}

cv::Mat FrameSource::read(int frame) {
  if (!is_video()) {
    cv::Mat rgb = prep::read_rgb(drive.image_path(frame));  // toi::Error naming a corrupt PNG
    if (rgb.cols != drive.image_width || rgb.rows != drive.image_height)
      throw Error(drive.image_path(frame), 0,
                  "is " + size_text(rgb.cols, rgb.rows) + ", frame 0 is " +
                      size_text(drive.image_width, drive.image_height) +
                      " (expected every frame of a drive to have one size)");
    return rgb;
  }
  if (frame != next_frame_)
    throw Error(video_path_, 0, "frames of a video are read in order: asked for frame " + std::to_string(frame) +
                                    ", the next is " + std::to_string(next_frame_));
  if (!capture_) capture_ = std::make_unique<cv::VideoCapture>(open_capture(video_path_));
  cv::Mat bgr, rgb;
  if (!capture_->read(bgr))
    throw Error(video_path_, 0, "cannot decode frame " + std::to_string(frame) + " (the first pass counted " +
                                    std::to_string(drive.num_frames) + ")");
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ++next_frame_;
  return rgb;
}

void FrameSource::rewind() {
  next_frame_ = 0;
  capture_.reset();
}

}  // namespace toi::infer
