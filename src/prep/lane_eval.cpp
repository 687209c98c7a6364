#include "prep/lane_eval.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/dataset.h"
#include "data/parsers.h"
#include "prep/flow.h"
#include "prep/manifest.h"

namespace toi::prep {

namespace fs = std::filesystem;

bool is_open_road(const std::vector<Polyline>& truth, double yaw_rate_deg_s, int width, int height,
                  const OpenRoadCriteria& criteria) {
  if (truth.empty() || std::abs(yaw_rate_deg_s) > criteria.max_yaw_rate_deg_s) return false;
  for (const auto& lane : truth) {
    if (lane.empty()) return false;
    float top = lane[0].y;
    cv::Point2f bottom = lane[0];
    for (const auto& p : lane) {
      top = std::min(top, p.y);
      if (p.y > bottom.y) bottom = p;
    }
    const bool reaches_far = top <= criteria.far_row * height;
    const bool starts_near = bottom.y >= height - criteria.edge_px || bottom.x <= criteria.edge_px ||
                             bottom.x >= width - criteria.edge_px;
    if (!reaches_far || !starts_near) return false;
  }
  return true;
}

double lane_precision(const LaneMatch& t) {
  const int n = t.true_positives + t.false_positives;
  return n > 0 ? double(t.true_positives) / n : 1.0;
}

double lane_recall(const LaneMatch& t) {
  const int n = t.true_positives + t.false_negatives;
  return n > 0 ? double(t.true_positives) / n : 1.0;
}

void add_match(LaneMatch& total, const LaneMatch& frame) {
  total.true_positives += frame.true_positives;
  total.false_positives += frame.false_positives;
  total.false_negatives += frame.false_negatives;
}

LaneEvaluation evaluate_lane_detector(const std::string& set_dir, const LaneConfig& config,
                                      const OpenRoadCriteria& criteria) {
  const fs::path lanes_root = fs::path(set_dir) / "lanes";
  if (!fs::is_directory(lanes_root)) throw Error("lane evaluation: no true-lane folder " + lanes_root.string());
  std::vector<std::string> drives;
  for (const auto& e : fs::directory_iterator(lanes_root))
    if (e.is_directory()) drives.push_back(e.path().filename().string());
  std::sort(drives.begin(), drives.end());

  LaneEvaluation out;
  for (const auto& id : drives) {
    const std::string drive = data::find_raw_drive_dir((fs::path(set_dir) / "raw").string(), id);
    if (drive.empty()) throw Error("lane evaluation: no drive folder raw/*/*_drive_" + id + "_sync under " + set_dir);
    const auto oxts = data::read_oxts_folder(drive);
    LaneDetector detector(config);
    for (int f = 0;; ++f) {
      const std::string truth_path = (lanes_root / id / (detail::frame_name(f) + ".lines.txt")).string();
      if (!file_exists(truth_path)) break;
      if (size_t(f) >= oxts.size()) throw Error("lane evaluation: no OXTS record of frame " + std::to_string(f) + " in " + drive);
      const cv::Mat image = read_rgb(drive + "/image_02/data/" + detail::frame_name(f) + ".png");
      const FrameLanes found = detector.detect(image);
      std::vector<Polyline> truth, predicted;
      for (const auto& lane : data::parse_culane_lines(read_file(truth_path), truth_path)) {
        Polyline p;
        for (const auto& [x, y] : lane.points) p.emplace_back(x, y);
        truth.push_back(p);
      }
      for (auto lane : found.polylines) {
        for (auto& p : lane) p = {p.x * image.cols, p.y * image.rows};
        predicted.push_back(lane);
      }
      const LaneMatch m = match_lanes(predicted, truth, image.cols, image.rows, 30, 0.5);
      add_match(out.all, m);
      ++out.frames;
      if (is_open_road(truth, oxts[size_t(f)].yaw_rate_deg_s(), image.cols, image.rows, criteria)) {
        add_match(out.open_road, m);
        ++out.open_road_frames;
      }
    }
  }
  return out;
}

}  // namespace toi::prep
