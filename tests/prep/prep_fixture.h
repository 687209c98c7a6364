#pragma once
// Small on-disk datasets for the prep tests: textured frames that move by a known amount, TOI
// annotation files, label PNGs and CULane lane files, written as the real tools write them.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/fs.h"

namespace toi::test {

// A smooth random texture [h, w] CV_8UC3 (blurred noise + a few shapes), reproducible by seed.
inline cv::Mat textured_image(int w, int h, unsigned seed) {
  cv::Mat noise(h, w, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat out;
  cv::GaussianBlur(noise, out, cv::Size(0, 0), 1.5);
  cv::normalize(out, out, 0, 255, cv::NORM_MINMAX);
  return out;
}

inline std::string frame_file(int frame, const std::string& ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%010d%s", frame, ext.c_str());
  return buf;
}

// Writes ROOT/raw/2011_09_26/2011_09_26_drive_ID_sync/image_02/data/%010d.png (frames of w x h
// cut from one texture, moving 1 px right and 1 px down per frame) and
// ROOT/annotations/ID.txt with one object at each annotated frame.
inline void write_drive(const std::string& root, const std::string& id, int frames, int w, int h,
                        const std::vector<int>& annotated, unsigned seed = 1) {
  const cv::Mat texture = textured_image(w + frames + 8, h + frames + 8, seed);
  const std::string dir = root + "/raw/2011_09_26/2011_09_26_drive_" + id + "_sync/image_02/data";
  make_dirs(dir);
  for (int f = 0; f < frames; ++f) {
    cv::Mat frame = texture(cv::Rect(frames - f, frames - f, w, h)).clone();
    cv::imwrite(dir + "/" + frame_file(f, ".png"), frame);
  }
  std::string text;
  for (int t : annotated) text += std::to_string(t) + " 1 10 10 30 30 1\n";
  make_dirs(root + "/annotations");
  atomic_write(root + "/annotations/" + id + ".txt", text);
}

// Writes DIR/ID/%010d.png label maps (train ids: road in the bottom half, sky on top, a car
// patch) of w x h for the given frames.
inline void write_labels(const std::string& dir, const std::string& id, const std::vector<int>& frames,
                         int w, int h) {
  make_dirs(dir + "/" + id);
  for (int f : frames) {
    cv::Mat labels(h, w, CV_8UC1, cv::Scalar(10));                      // sky
    labels(cv::Rect(0, h / 2, w, h - h / 2)).setTo(0);                 // road
    labels(cv::Rect(w / 4, h / 2, w / 4, h / 4)).setTo(13);            // car
    cv::imwrite(dir + "/" + id + "/" + frame_file(f, ".png"), labels);
  }
}

// Writes DIR/ID/%010d.lines.txt with two lanes in CLRNet's output convention (x y pairs from
// the bottom row upwards, pixels of the w x h frame).
inline void write_culane(const std::string& dir, const std::string& id, const std::vector<int>& frames,
                         int w, int h) {
  make_dirs(dir + "/" + id);
  for (int f : frames) {
    std::string text;
    for (double x0 : {0.25 * w, 0.75 * w}) {
      for (int k = 0; k < 5; ++k) {
        const double y = h - 1 - k * (h / 10.0);
        const double x = x0 + (0.5 * w - x0) * (k / 8.0);
        text += std::to_string(x) + " " + std::to_string(y) + " ";
      }
      text += "\n";
    }
    atomic_write(dir + "/" + id + "/" + frame_file(f, ".lines.txt"), text);
  }
}

}  // namespace toi::test
