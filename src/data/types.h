#pragma once
// Plain data types of the data layer: rows of every real format, drives and clips.
// No LibTorch, no OpenCV: the model, preprocessing and training consume these unchanged.
#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace toi::data {

// Axis-aligned box in pixels of the original frame: x1y1 top-left, x2y2 bottom-right.
struct Box {
  float x1 = 0, y1 = 0, x2 = 0, y2 = 0;
  float width() const { return x2 - x1; }
  float height() const { return y2 - y1; }
  bool degenerate() const { return x2 <= x1 || y2 <= y1; }
};

// ---- rows of the real formats ---------------------------------------------------------
// TOI: `frame obj_id x1 y1 x2 y2 label`, label 1 = important.
struct AnnotationRow {
  int frame = 0;   // 0-based index of image_02/data/%010d.png
  int obj_id = 0;  // track id local to the drive
  Box box;
  int label = 0;   // 1 important, 0 not
};

// Ohn-Bar: `frame obj_id x y w h rank` per subject (rank 1 high, 2 moderate, 3 low).
struct OhnBarRow {
  int frame = 0;
  int obj_id = 0;
  float x = 0, y = 0, w = 0, h = 0;
  int rank = 0;
};

// KITTI raw OXTS: 30 values a line (see dataformat.txt).
struct OxtsRecord {
  std::array<double, 30> values{};
  static constexpr int kYawRateIndex = 22;  // wu: rotation about the up axis, rad/s, + = left
  double yaw_rate_rad_s() const { return values[kYawRateIndex]; }
  double yaw_rate_deg_s() const;            // wu in deg/s (the paper's E and beta)
  double forward_speed() const { return values[8]; }  // vf, m/s
};

// MOTChallenge boxes (gt.txt, det.txt, a tracker's output): `frame, id, bb_left, bb_top,
// bb_width, bb_height, conf, ...`, comma separated, frames 1-based.
struct MotRow {
  int frame = 0;     // 0-based: the file's frame - 1 (KITTI and TOI count from 0)
  int track_id = 0;  // the file's id
  Box box;           // x1 = bb_left, y1 = bb_top, x2 = bb_left + bb_width, y2 = bb_top + bb_height
  double conf = 1;   // column 7 (1 when absent)
};

// One detector box of one frame, before tracking: no id yet.
struct Detection {
  int frame = 0;      // 0-based (MOT det.txt: the file's frame - 1)
  Box box;            // pixels x1y1x2y2, positive width and height
  double score = 1;   // detector confidence in [0, 1]
  std::string type;   // KITTI type (Car, Pedestrian, ...) or COCO road-user name; "" when unknown
};

// Pinhole intrinsics of one camera (pixels).
struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

// KITTI tracking label_02: 17 columns.
struct TrackingRow {
  int frame = 0;
  int track_id = 0;
  std::string type;        // Car, Van, Truck, Pedestrian, Person_sitting, Cyclist, Tram, Misc
  int truncated = 0;
  int occluded = 0;
  double alpha = 0;
  Box box;                 // left, top, right, bottom
  std::array<double, 3> dimensions{};  // h w l (m)
  std::array<double, 3> location{};    // x y z camera coords (m)
  double rotation_y = 0;
};

// One lane of a CULane `.lines.txt` file: points (x, y) in pixels, as written.
struct Lane {
  std::vector<std::pair<float, float>> points;
};

// ---- drives and clips ------------------------------------------------------------------
// A drive: a KITTI raw folder (optional: image-free runs have none) + its annotation file.
struct Drive {
  std::string id;              // "0009" (from 2011_09_26_drive_0009_sync)
  std::string raw_dir;         // .../2011_09_26_drive_0009_sync, or empty
  std::string annotation_file; // where the rows came from
  std::vector<AnnotationRow> rows;       // sorted by (frame, obj_id)
  std::vector<double> yaw_rate_deg_s;    // per frame (from OXTS); empty when no OXTS
  std::vector<double> forward_speed_m_s; // per frame (OXTS vf); empty when no OXTS folder
  int num_frames = 0;          // frames of the drive (images, else last annotated frame + 1)
  int image_width = 1242;      // pixels of the original frames
  int image_height = 375;
  std::string source;          // "" = the scored annotation folder; else a data.sources entry's
                               // label (its prefix): in training only, never scored
  double weight = 1.0;         // sample weight of the drive's objects in training

  bool train_only() const { return !source.empty(); }
  std::string image_path(int frame) const;  // raw_dir/image_02/data/%010d.png
  std::vector<int> annotated_frames() const;  // sorted, unique
};

// One object of a clip: its box at each of the T frames, and its label at the last frame.
struct ClipObject {
  int obj_id = 0;
  std::vector<Box> boxes;      // [T] pixels of the original frame; held nearest where missing
  std::vector<bool> observed;  // [T] true where the track really had a box at that frame
  int label = 0;               // at the clip's last frame
  bool clamped = false;        // a degenerate box was clamped to min_box_px
};

// A clip: T frames ending at an annotated frame.
struct Clip {
  std::string drive_id;
  int end_frame = 0;           // the annotated frame the clip ends at
  std::vector<int> frames;     // [T] drive frame indices; before the drive's start, frame 0 repeats
  std::vector<ClipObject> objects;  // every object of the last frame (after the degenerate policy)
  double yaw_rate_deg_s = 0;   // E: yaw rate at the clip's first frame (deg/s, + = left)
  int skipped_degenerate = 0;  // objects dropped by the skip policy
  double weight = 1.0;         // sample weight of its objects in training (the drive's)
};

// A clip identified within a dataset: (drive id, end frame).
using ClipKey = std::pair<std::string, int>;

}  // namespace toi::data
