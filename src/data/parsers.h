#pragma once
// Parsers of every real format: pure functions over text. `origin` names the file in errors.
// Each returns rows or throws toi::Error naming the file, the line and what was expected.
// Empty input: zero rows for TOI / Ohn-Bar / tracking / CULane (a drive may have no objects,
// a frame no lanes); an error for OXTS (a record is one line of 30 values) and timestamps.
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "data/types.h"

namespace toi::data {

// TOI: `frame obj_id x1 y1 x2 y2 label` (7 columns; frame, obj_id >= 0; label 0 or 1; finite
// coordinates). A (frame, obj_id) pair given twice is an error. Degenerate boxes are kept
// (counted and handled by the dataset's degenerate policy).
std::vector<AnnotationRow> parse_toi(std::string_view text, const std::string& origin);

// Ohn-Bar: `frame obj_id x y w h rank` (7 columns; frame, obj_id >= 0; rank 1, 2 or 3).
// Repeated (frame, obj_id) lines are kept as written (read_ohnbar_drive resolves them).
std::vector<OhnBarRow> parse_ohnbar(std::string_view text, const std::string& origin);

// One KITTI raw OXTS file: one line of exactly 30 numbers.
OxtsRecord parse_oxts(std::string_view text, const std::string& origin);

// KITTI `timestamps.txt`: `YYYY-MM-DD HH:MM:SS.fffffffff` a line -> seconds since the first.
std::vector<double> parse_timestamps(std::string_view text, const std::string& origin);

// KITTI tracking label_02: 17 columns; DontCare rows are dropped (after their columns parse).
// Types must be KITTI's (Car .. Misc, DontCare); truncated 0..2, occluded 0..3, track_id >= 0.
std::vector<TrackingRow> parse_kitti_tracking(std::string_view text, const std::string& origin);

// MOTChallenge: `frame, id, bb_left, bb_top, bb_width, bb_height[, conf[, x, y, z | class,
// visibility]]` (6 to 10 comma-separated numbers; spaces around commas allowed). frame >= 1
// (becomes frame - 1), id >= 0 (-1, an untracked detection, is an error: the boxes need track
// ids), width and height >= 0. Rows with conf = 0 are dropped: in MOTChallenge ground truth
// column 7 is the "consider" flag and 0 marks boxes to ignore; a tracker's confidences are kept
// as they are (no threshold). Columns 8-10 are checked as numbers and otherwise ignored.
std::vector<MotRow> parse_mot(std::string_view text, const std::string& origin);
// Detections, before tracking (the tracker's input). Every row: finite coordinates, width and
// height > 0, a score in [0, 1], frames in non-decreasing order (an online tracker reads them
// in time order: "frame 3 after frame 5" is an error naming the line).
//   MOT det.txt: `frame, id, bb_left, bb_top, bb_width, bb_height, score[, x, y, z]` (7 to 10
//   columns, frames from 1; the id is -1 by convention and ignored).
//   KITTI: the 17 tracking label_02 columns then `score` (18; the track_id, -1 by convention,
//   is ignored; DontCare rows are dropped; the type is kept).
std::vector<Detection> parse_mot_detections(std::string_view text, const std::string& origin);
std::vector<Detection> parse_kitti_detections(std::string_view text, const std::string& origin);
// `format`: "mot" | "kitti"; throws toi::Error naming `origin` for another.
std::vector<Detection> parse_detections(std::string_view text, const std::string& origin,
                                        const std::string& format);
// MOT det.txt rows of `detections` (frames from 1, id -1; 2 decimals for boxes, 6 for scores).
std::string mot_detection_rows(const std::vector<Detection>& detections);

// KITTI `calib_cam_to_cam.txt`: the intrinsics of camera `camera` ("02": the left colour
// camera of image_02) from its `P_rect_XX:` line (12 numbers: fx 0 cx tx 0 fy cy ty 0 0 1 0).
// Other lines are ignored. Throws toi::Error naming the file when the line is missing or bad.
CameraIntrinsics parse_kitti_calibration(std::string_view text, const std::string& origin,
                                         const std::string& camera = "02");
// Per-frame yaw rates: `frame,yaw_rate_deg_s` a line (comma or whitespace separated, deg/s,
// + = turning left), an optional header line whose first field is `frame`. Frames must be
// 0, 1, 2, ... in order. Returns one yaw rate per frame. Empty input is an error.
std::vector<double> parse_yaw_csv(std::string_view text, const std::string& origin);
// CULane `.lines.txt`: one lane a line, `x y x y ...` pixels. A lane with fewer than 2 points
// is an error (it cannot be resampled).
std::vector<Lane> parse_culane_lines(std::string_view text, const std::string& origin);

// ---- folder readers (read files, then call the parsers) ----

// Reads every oxts/data/%010d.txt of a KITTI raw drive folder, in frame order.
std::vector<OxtsRecord> read_oxts_folder(const std::string& drive_dir);
// The same for a folder holding the %010d.txt files itself (a drive's oxts/data).
std::vector<OxtsRecord> read_oxts_records(const std::string& data_dir);

// How read_ohnbar_drive merges the subjects' ranks (data.ohnbar_merge).
enum class OhnBarMerge {
  kAnnotated,  // "annotated": the every-10th annotated frames only, lower median (median_rank)
  kPchip,      // "pchip": Ohn-Bar's code, every frame of each track's extent (below)
};
// "annotated" or "pchip" -> the merge; anything else is a toi::Error naming both.
OhnBarMerge ohnbar_merge_from_name(const std::string& name);

// The median of an Ohn-Bar vote. For an even count it is the LOWER median (the smaller of
// the two middle ranks, i.e. the more important one): sorted r[0..n-1] -> r[(n-1)/2]. So an
// object is important at rank 1 when at least half of the subjects that ranked it gave 1.
int median_rank(std::vector<int> ranks);

// Ohn-Bar's "conservative vote" (filter_annotations.m: ceil(nanmedian(ranks))): the median
// rounded UP, towards the less important rank. Odd count: the middle rank; even count:
// ceil of the mean of the two middle ranks (1 2 -> 2, 1 3 -> 2, 1 1 2 2 -> 2; 1 1 2 -> 1).
int median_rank_up(std::vector<int> ranks);

// One subject's ranks of one track spread to every frame first..last (append_ranking.m):
// `frames` strictly increasing (one rank each, 1..3). One annotation: that rank on every frame;
// two or more: round(pchip(frames, ranks, f)) (MATLAB round: halves away from zero; a value
// within 1e-9 of a half is taken as the half, which the interpolant is there exactly), clipped
// to 1..3, with pchip's extrapolation outside [frames.front(), frames.back()].
// Returns last - first + 1 ranks; toi::Error when frames is empty or last < first.
std::vector<int> interpolate_track_ranks(const std::vector<int>& frames,
                                         const std::vector<int>& ranks, int first, int last);

// Ohn-Bar: combines the subjects S1..S18 under `root` for one drive ("0005").
// File names `YYYY_MM_DD_drive_XXXX_sync*.txt` (any numeric suffix) directly in a subject
// folder; subfolders (`old/` superseded, `new/` partial copies) are ignored; two files of one
// subject for the same drive are an error; subjects without a file for the drive are skipped.
// A subject who ranked a (frame, obj_id) on several lines counts once, with its LAST line
// (its final answer). Boxes are x, y, w, h -> x1 y1 x2 y2. Returns TOI-style rows sorted by
// (frame, obj_id), label 1 when the merged rank <= important_rank:
//   kAnnotated: one row per (frame, obj_id) ranked by at least one subject (the every-10th
//     frames); merged rank = median_rank (lower median) of the subjects that ranked it; box
//     from the first subject (S1 first) that ranked it.
//   kPchip (Ohn-Bar's append_ranking.m + filter_annotations.m): a track (obj_id) spans every
//     frame from its first to its last annotated frame over all subjects (KITTI's tracklet
//     extents are not in this data). Per subject that ranked the track at least once,
//     interpolate_track_ranks over that extent; a subject who never ranked it has no vote.
//     Merged rank per (frame, obj_id) = median_rank_up of the votes. Box: at an annotated
//     frame the first subject's box there; between two annotated frames of the track, (x, y,
//     w, h) linearly interpolated between the nearest ones (held constant outside).
// `votes` (optional) receives, per (frame, obj_id) returned, one rank per voting subject in
// subject order (kPchip: the interpolated ranks). The default merge is kAnnotated, the rule
// this function had before data.ohnbar_merge existed; load_drives passes the config's.
std::vector<AnnotationRow> read_ohnbar_drive(
    const std::string& root, const std::string& drive_id, int important_rank,
    std::map<std::pair<int, int>, std::vector<int>>* votes = nullptr,
    OhnBarMerge merge = OhnBarMerge::kAnnotated);

// Drive ids that have Ohn-Bar files under `root` (sorted).
std::vector<std::string> list_ohnbar_drives(const std::string& root);

}  // namespace toi::data
