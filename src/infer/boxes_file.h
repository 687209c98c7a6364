#pragma once
// The boxes `toi predict` scores: one file of tracked boxes for one drive, in TOI
// (`frame obj_id x1 y1 x2 y2 label`), KITTI tracking (label_02, 17 columns) or MOTChallenge
// (`frame, id, left, top, width, height, conf, ...`, 1-based frames: data::parse_mot) format, read with
// the data layer's parsers and checked against the drive it is used with.
#include <map>
#include <string>
#include <vector>

#include "data/types.h"

namespace toi::infer {

// One object of one frame, as given: a track id unique within the frame and its box.
struct TrackedBox {
  int track_id = 0;
  data::Box box;   // pixels of the original frame, x1y1x2y2
  int label = -1;  // TOI: the annotated label (0/1); -1 when the file has none
};

struct BoxesFile {
  std::string path;
  std::string format;                           // toi | kitti-tracking | mot | tracks (of detections)
  std::map<int, std::vector<TrackedBox>> frames;  // frame -> its boxes (sorted by track id)
  int last_frame = -1;                          // largest frame with a box; -1 when empty

  // The boxes of `frame` (empty when the frame has none).
  const std::vector<TrackedBox>& at(int frame) const;
};

// Reads and validates a boxes file. format: "toi" | "kitti-tracking" | "mot". Throws toi::Error naming
// the file (and the line, for parse errors) on: an unknown format, a parse error, a negative
// frame, a track id used twice in one frame ("track id 3 appears twice in frame 12").
BoxesFile read_boxes_file(const std::string& path, const std::string& format);

// The boxes a tracker made of a detections file (track::track_detections: 0-based frames, ids);
// `path` names that detections file in errors. format = "tracks".
BoxesFile boxes_from_tracks(const std::string& path, const std::vector<data::MotRow>& rows);

// Checks that `boxes` belongs to a drive of `num_frames` frames whose id is `drive_id` ("0009";
// may be empty). Throws toi::Error naming the boxes file when a box lies at a frame >= num_frames
// (the file is for a longer drive), or when a TOI file named `XXXX.txt` names another drive.
void check_boxes_match_drive(const BoxesFile& boxes, int num_frames, const std::string& drive_id);

// The 4-digit drive id of a KITTI raw folder name ("2011_09_26_drive_0009_sync" -> "0009") or of
// a name that starts with "drive_" (the annotated video "drive_0012.mp4" -> "0012"), or "" when
// the name has none.
std::string drive_id_of_folder(const std::string& drive_dir);

}  // namespace toi::infer
