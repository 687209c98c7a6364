#include "infer/boxes_file.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "core/error.h"
#include "core/text.h"
#include "data/parsers.h"

namespace toi::infer {
namespace fs = std::filesystem;

const std::vector<TrackedBox>& BoxesFile::at(int frame) const {
  static const std::vector<TrackedBox> kNone;
  auto it = frames.find(frame);
  return it == frames.end() ? kNone : it->second;
}

namespace {

// Sorts each frame's boxes by track id and checks that no id is given twice in a frame.
void finish_frames(BoxesFile& out) {
  for (auto& [frame, list] : out.frames) {
    std::stable_sort(list.begin(), list.end(),
                     [](const TrackedBox& a, const TrackedBox& b) { return a.track_id < b.track_id; });
    for (size_t i = 1; i < list.size(); ++i)
      if (list[i].track_id == list[i - 1].track_id)
        throw Error(out.path, 0,
                    "track id " + std::to_string(list[i].track_id) + " appears twice in frame " +
                        std::to_string(frame) + " (expected one box per track and frame)");
    out.last_frame = std::max(out.last_frame, frame);
  }
}

}  // namespace

BoxesFile read_boxes_file(const std::string& path, const std::string& format) {
  BoxesFile out;
  out.path = path;
  out.format = format;
  const std::string text = read_file(path);
  auto add = [&](int frame, int track_id, const data::Box& box, int label) {
    if (frame < 0) throw Error(path, 0, "negative frame " + std::to_string(frame));
    out.frames[frame].push_back(TrackedBox{track_id, box, label});
  };
  if (format == "toi") {
    for (const auto& row : data::parse_toi(text, path)) add(row.frame, row.obj_id, row.box, row.label);
  } else if (format == "kitti-tracking") {
    for (const auto& row : data::parse_kitti_tracking(text, path))
      add(row.frame, row.track_id, row.box, -1);
  } else if (format == "mot") {
    for (const auto& row : data::parse_mot(text, path)) add(row.frame, row.track_id, row.box, -1);
  } else {
    throw Error(path, 0, "unknown boxes format '" + format + "' (expected toi, kitti-tracking or mot)");
  }
  finish_frames(out);
  return out;
}

BoxesFile boxes_from_tracks(const std::string& path, const std::vector<data::MotRow>& rows) {
  BoxesFile out;
  out.path = path;
  out.format = "tracks";
  for (const auto& row : rows) out.frames[row.frame].push_back(TrackedBox{row.track_id, row.box, -1});
  finish_frames(out);
  return out;
}

std::string drive_id_of_folder(const std::string& drive_dir) {
  std::string name = fs::path(drive_dir).lexically_normal().filename().string();
  if (name.empty()) name = fs::path(drive_dir).lexically_normal().parent_path().filename().string();
  // "..._drive_0009_sync" (KITTI) or a name that starts with "drive_0009" (toi's own videos).
  const std::string key = "drive_";
  size_t pos = name.rfind("_" + key);
  pos = pos != std::string::npos ? pos + 1 : (name.rfind(key, 0) == 0 ? 0 : std::string::npos);
  if (pos == std::string::npos || pos + key.size() + 4 > name.size()) return "";
  std::string id = name.substr(pos + key.size(), 4);
  for (char c : id)
    if (!std::isdigit(static_cast<unsigned char>(c))) return "";
  return id;
}

void check_boxes_match_drive(const BoxesFile& boxes, int num_frames, const std::string& drive_id) {
  if (boxes.last_frame >= num_frames)
    throw Error(boxes.path, 0,
                "has boxes at frame " + std::to_string(boxes.last_frame) + " but the drive has " +
                    std::to_string(num_frames) + " frames (0.." + std::to_string(num_frames - 1) +
                    "): is it the boxes file of another drive?");
  if (boxes.format == "toi" && !drive_id.empty()) {
    const std::string stem = fs::path(boxes.path).stem().string();
    const bool numbered = stem.size() == 4 && std::all_of(stem.begin(), stem.end(), [](char c) {
                            return std::isdigit(static_cast<unsigned char>(c));
                          });
    if (numbered && stem != drive_id)
      throw Error(boxes.path, 0,
                  "is the TOI annotation of drive " + stem + " but the frames are drive " + drive_id +
                      " (expected " + drive_id + ".txt)");
  }
}

}  // namespace toi::infer
