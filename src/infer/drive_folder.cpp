#include "infer/drive_folder.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <regex>

#include "core/error.h"
#include "data/parsers.h"
#include "infer/boxes_file.h"

namespace toi::infer {
namespace fs = std::filesystem;

namespace {

// "0..4, 8..20": the runs of a sorted list of frame numbers.
std::string runs(const std::vector<int>& frames) {
  std::string out;
  for (size_t i = 0; i < frames.size();) {
    size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    if (!out.empty()) out += ", ";
    out += std::to_string(frames[i]) + (j > i ? ".." + std::to_string(frames[j]) : "");
    i = j + 1;
  }
  return out;
}

}  // namespace

data::Drive open_drive_folder(const std::string& drive_dir, bool* has_oxts) {
  const fs::path images = fs::path(drive_dir) / "image_02" / "data";
  std::error_code ec;
  if (!fs::is_directory(images, ec))
    throw Error(drive_dir, 0, "expected a KITTI raw drive folder with image_02/data/%010d.png");
  static const std::regex kName("([0-9]{10})\\.png");
  std::vector<int> frames;
  for (const auto& entry : fs::directory_iterator(images)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, m, kName)) frames.push_back(std::stoi(m[1].str()));
  }
  std::sort(frames.begin(), frames.end());
  if (frames.empty()) throw Error(images.string(), 0, "expected frames %010d.png, found none");
  for (size_t i = 0; i < frames.size(); ++i)
    if (frames[i] != static_cast<int>(i)) {
      char name[32];
      std::snprintf(name, sizeof name, "%010zu.png", i);
      throw Error(images.string(), 0,
                  std::string("frame ") + name + " is missing (found " + runs(frames) +
                      "): frames must be numbered from 0 without gaps (flow and clips need "
                      "consecutive frames)");
    }

  data::Drive drive;
  drive.raw_dir = drive_dir;
  drive.id = drive_id_of_folder(drive_dir);
  if (drive.id.empty()) drive.id = fs::path(drive_dir).lexically_normal().filename().string();
  drive.num_frames = static_cast<int>(frames.size());
  const std::string first = drive.image_path(0);
  const cv::Mat probe = cv::imread(first, cv::IMREAD_COLOR);
  if (probe.empty()) throw Error(first, 0, "cannot decode this image (expected a PNG frame)");
  drive.image_width = probe.cols;
  drive.image_height = probe.rows;

  const bool oxts = fs::is_directory(fs::path(drive_dir) / "oxts" / "data", ec);
  if (has_oxts) *has_oxts = oxts;
  if (oxts) {
    const auto records = data::read_oxts_folder(drive_dir);
    if (static_cast<int>(records.size()) < drive.num_frames)
      throw Error((fs::path(drive_dir) / "oxts" / "data").string(), 0,
                  "has " + std::to_string(records.size()) + " records for " +
                      std::to_string(drive.num_frames) + " frames (expected one per frame)");
    for (int f = 0; f < drive.num_frames; ++f) drive.yaw_rate_deg_s.push_back(records[f].yaw_rate_deg_s());
  } else {
    drive.yaw_rate_deg_s.assign(drive.num_frames, 0.0);
  }
  return drive;
}

}  // namespace toi::infer
