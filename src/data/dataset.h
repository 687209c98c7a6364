#pragma once
// Drives and clips: a drive = KITTI raw folder (optional) + its annotation file; a clip = T
// frames ending at an annotated frame (DESIGN.md "Data").
#include <string>
#include <utility>
#include <vector>

#include "data/config.h"
#include "data/types.h"

namespace toi::data {

// Loads every drive of an annotation folder, sorted by drive id; rows sorted by (frame, obj_id).
//   TOI: every file `<digits>.txt` directly in the folder is a drive (id = the digits); other
//        files are ignored.
//   Ohn-Bar: subject folders S1..S18, combined per drive by read_ohnbar_drive with
//        config.ohnbar_merge, important when the merged rank <= config.ohnbar_important_rank.
//        pchip (default, Ohn-Bar's code): each subject's ranks interpolated along the track to
//        every frame of its [first, last] annotated frame, merged by the median rounded up;
//        so every frame of a track is an annotated frame (one clip each, boxes interpolated).
//        annotated: only the every-10th frames the subjects ranked, lower median.
// `raw_root` (may be empty) holds <date>/<date>_drive_XXXX_sync (find_raw_drive_dir). Per drive:
//   num_frames: the frames of raw image_02/data when present (numbered 0..n-1 without gaps;
//        an annotated frame without an image is an error), else last annotated frame + 1.
//   image size: read from the PNG header of frame 0 when present, else 1242x375.
//   yaw_rate_deg_s: from raw oxts/data when present (at least one record per frame), else empty.
// A drive without a raw folder under `raw_root` is image-free (raw_dir empty).
std::vector<Drive> load_drives(const std::string& annotations_dir, const std::string& raw_root,
                               const DataConfig& config);

// The drives of a run: load_drives of `annotations_dir` (the scored folder, config.drives
// applied) and then of every config.sources entry (in training only: Drive::source = its
// prefix, ids = prefix + id, weight = its weight; config.drives does not apply; raw folders
// found under `raw_root` by the unprefixed id), sorted by id. Throws toi::Error naming the entry
// for a folder that does not exist, a weight <= 0, and a drive id two folders share.
std::vector<Drive> load_sources(const std::string& annotations_dir, const std::string& raw_root,
                                const DataConfig& config);

// The clip ending at `end_frame` (an annotated frame: else an error) of `drive`, T =
// config.clip_length. frames[t] = max(0, end_frame - (T-1) + t): frames before the drive's
// start repeat frame 0. E = yaw_rate_deg_s[frames[0]], 0 when the drive has no OXTS.
// Objects: every row of the last frame, in obj_id order. boxes[t] is the track's (same obj_id)
// box at frames[t] (observed[t] = true); where the track has none, its box nearest in time
// (observed[t] = false; on a tie between an earlier and a later box, the EARLIER one).
// Degenerate policy, for boxes with a side < config.min_box_px (every x2<=x1 or y2<=y1 box):
//   clamp: each such box of boxes[] grows to min_box_px about its centre; ClipObject::clamped.
//   skip:  such boxes are no observation (the nearest usable box is held instead); an object
//          whose last-frame box is such a box is dropped and counted in Clip::skipped_degenerate
//          (a clip may then hold no objects).
Clip build_clip(const Drive& drive, int end_frame, const DataConfig& config);

// One clip per annotated frame of the drive, in frame order (same rules as build_clip).
std::vector<Clip> build_clips(const Drive& drive, const DataConfig& config);

// ---- helpers ----
// A box with a side shorter than min_box_px (so every degenerate box, for min_box_px > 0).
bool too_small(const Box& box, double min_box_px);
// The box with each side shorter than min_box_px grown to min_box_px about its centre.
Box clamp_box(const Box& box, double min_box_px);
// (width, height) from a PNG file's IHDR chunk (first 24 bytes); toi::Error when not a PNG.
std::pair<int, int> read_png_size(const std::string& path);
// The raw folder of a drive under raw_root: raw_root/2011_09_26/2011_09_26_drive_XXXX_sync if
// it exists, else the one raw_root/<YYYY_MM_DD>/<YYYY_MM_DD>_drive_XXXX_sync (two: an error);
// "" when there is none or raw_root is empty.
std::string find_raw_drive_dir(const std::string& raw_root, const std::string& drive_id);

}  // namespace toi::data
