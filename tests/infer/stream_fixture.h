#pragma once
// A small synthetic drive for the inference tests: frames with texture and moving boxes, tracks
// that appear, disappear, pause and come back, a degenerate box, a frame without objects, and a
// yaw rate that turns left and right. Sizes are tiny so that the tests stay fast. `write_drive`
// writes it as a KITTI raw drive folder with TOI boxes and label PNGs.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <map>
#include <vector>

#include "config/experiment.h"
#include "core/fs.h"
#include "data/types.h"
#include "infer/boxes_file.h"
#include "test_util.h"

namespace toi::infer::test {

constexpr int kWidth = 160, kHeight = 96;

// The tiny model: S = 64, C = 64, R = 2, H = 16, T = 4.
inline ExperimentConfig tiny_config() {
  ExperimentConfig c;
  c.model.input_size = 64;
  c.prep.input_size = 64;
  c.model.backbone_width = 8;
  c.model.roi_size = 2;
  c.model.hidden = 16;
  c.model.heads = 2;
  c.model.oie_hidden = 8;
  c.data.clip_length = 4;
  c.train.threads = 2;
  return c;
}

// Track lifetimes over `frames` frames (frame -> boxes), in original pixels.
inline std::map<int, std::vector<TrackedBox>> drive_boxes(int frames) {
  std::map<int, std::vector<TrackedBox>> out;
  auto box = [](float x, float y, float w, float h) { return data::Box{x, y, x + w, y + h}; };
  for (int f = 0; f < frames; ++f) {
    auto& list = out[f];
    if (f == 13) continue;  // no objects at all in frame 13
    list.push_back({1, box(10 + 2.0f * f, 40, 30, 20), f % 3 == 0});  // always there (but 13)
    if (f >= 3 && f <= 9) list.push_back({2, box(100 - 3.0f * f, 30 + f, 20, 25), 1});  // appears, disappears
    if (f <= 2 || f >= 7) list.push_back({3, box(60 + f, 60, 25 + f % 4, 18), 0});     // pauses 3..6 (tie at 5)
    if (f >= 10) {
      data::Box b = box(120 - 2.0f * f, 20, 16, 16);
      if (f == 11) b.x2 = b.x1;  // degenerate at frame 11
      if (f == 15) b.y2 = b.y1 - 1;
      list.push_back({4, b, 1});
    }
    if (f == 5 || f == 16) list.push_back({7, box(5, 5, 12, 10), 0});  // flashes twice
  }
  return out;
}

inline double drive_yaw(int f) { return 5.0 * std::sin(f / 3.0); }  // deg/s: left, straight, right

// RGB frame f: smooth texture panning, boxes drawn in.
inline cv::Mat drive_frame(int f, const std::vector<TrackedBox>& boxes) {
  cv::Mat img(kHeight, kWidth, CV_8UC3);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(128 + 100 * std::sin((x + 3 * f) / 9.0)),
                                          static_cast<uchar>(128 + 90 * std::cos((y - f) / 7.0)),
                                          static_cast<uchar>((x * y + 11 * f) % 255));
  for (const auto& b : boxes)
    cv::rectangle(img, cv::Point(b.box.x1, b.box.y1), cv::Point(b.box.x2, b.box.y2),
                  cv::Scalar(40 * b.track_id, 255 - 30 * b.track_id, 90), cv::FILLED);
  return img;
}

// G of frame f: a label map (road below, car boxes) coloured with the Cityscapes palette.
inline cv::Mat drive_labels(int f, const std::vector<TrackedBox>& boxes) {
  cv::Mat ids(kHeight, kWidth, CV_8UC1, cv::Scalar(2));
  cv::rectangle(ids, cv::Rect(0, kHeight / 2 + (f % 5), kWidth, kHeight / 2), cv::Scalar(0), cv::FILLED);
  for (const auto& b : boxes)
    if (!b.box.degenerate())
      cv::rectangle(ids, cv::Point(b.box.x1, b.box.y1), cv::Point(b.box.x2, b.box.y2), cv::Scalar(13), cv::FILLED);
  return ids;
}

inline std::string name10(int f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%010d", f);
  return buf;
}

// DIR/raw/2011_09_26/2011_09_26_drive_0042_sync (frames + OXTS), DIR/0042.txt (TOI boxes),
// DIR/semantic/0042/%010d.png (train ids). Returns the drive folder.
inline std::string write_drive(const ::toi::test::TempDir& tmp, int frames) {
  const std::string drive = tmp / "raw/2011_09_26/2011_09_26_drive_0042_sync";
  make_dirs(drive + "/image_02/data");
  make_dirs(drive + "/oxts/data");
  make_dirs(tmp / "semantic/0042");
  const auto boxes = drive_boxes(frames);
  std::string rows;
  for (int f = 0; f < frames; ++f) {
    cv::Mat bgr;
    cv::cvtColor(drive_frame(f, boxes.at(f)), bgr, cv::COLOR_RGB2BGR);
    cv::imwrite(drive + "/image_02/data/" + name10(f) + ".png", bgr);
    cv::imwrite(tmp / ("semantic/0042/" + name10(f) + ".png"), drive_labels(f, boxes.at(f)));
    std::string oxts;
    for (int i = 0; i < 30; ++i)
      oxts += (i == 22 ? std::to_string(drive_yaw(f) * M_PI / 180.0) : std::string("0.1")) + " ";
    atomic_write(drive + "/oxts/data/" + name10(f) + ".txt", oxts + "\n");
    for (const auto& b : boxes.at(f)) {
      char line[128];
      std::snprintf(line, sizeof line, "%d %d %.1f %.1f %.1f %.1f %d\n", f, b.track_id, b.box.x1, b.box.y1, b.box.x2,
                    b.box.y2, b.label);
      rows += line;
    }
  }
  atomic_write(tmp / "0042.txt", rows);
  return drive;
}

}  // namespace toi::infer::test
