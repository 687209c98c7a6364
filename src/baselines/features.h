#pragma once
// Hand features of an object's boxes, one row per object of a clip, for the box-level baselines.
// Standard library only (+ toi_data's types).
//
// Conventions of both sets: positions are frame-relative (x / width, y / height of the drive's
// original frames); a clip's last frame t = T-1 is "now"; a data::ClipObject has boxes[T]
// (held nearest in time where the track has no box) and observed[T]. For a box
// (x1, y1, x2, y2): cx = (x1 + x2) / 2, cy = (y1 + y2) / 2, w = x2 - x1, h = y2 - y1,
// bottom = y2 (all frame-relative). "Observed" always means observed[t] = true.
//
// ---- set "box" (28 columns, in this order) ------------------------------------------------
// geometry now (8):
//   cx, cy, w, h          of boxes[T-1]
//   area                  w * h
//   center_offset         |cx - 0.5|
//   bottom                y2
//   aspect                w_px / max(h_px, 1 px) (pixels)
// motion against the earliest OBSERVED box p of the track at t in
// [max(0, T-1-motion_window), T-2] (4):
//   dcx, dh, dbottom      cx - cx_p, h - h_p, bottom - bottom_p   (0 when there is no such box)
//   has_past              1 if such a box exists, else 0
// longer motion: the same against the earliest observed box at t in [0, T-2], the whole clip (4):
//   dcx_clip, dh_clip, dbottom_clip, has_past_clip
// track age (1):
//   age                   (number of observed frames among the T) / T
// context among the clip's objects (all n objects of the last frame) (10):
//   log_objects           log(1 + n)
//   rank_height           r / (n - 1), r = number of objects strictly taller (0 = tallest,
//                         1 = shortest; tied objects share a rank); 0 when n = 1
//   rank_bottom           the same with r = objects strictly lower on screen (larger y2):
//                         0 = lowest on screen (nearest)
//   rank_center           the same with r = objects strictly more central (smaller |cx - 0.5|)
//   is_tallest            1 when rank_height = 0 (no object is taller), else 0
//   rank_area             the normalised rank by area w * h (0 = largest)
//   is_largest            1 when rank_area = 0 (no object is larger), else 0
//   height_rel, area_rel  h / max h, area / max area over the clip's objects
//   nearest               distance between this box's centre and the nearest other box's
//                         centre (frame-relative units), at most 1; 1 when it is alone
// ego (1):
//   ego_yaw               clip.yaw_rate_deg_s / 2.2 clipped to [-5, 5] (beta = 2.2 deg/s, the
//                         paper's turn threshold; 0 when the drive has no OXTS, as the clip's E)
// with baseline.cue_features, three columns that each state one cue of baselines/cues.h on its
// own (31 columns):
//   path_ground           |cx - 0.5| / max(bottom - 0.45, 0.02), at most 10: the offset from the
//                         image's centre line over the depth a flat road gives the box's foot
//                         (0.45 = the horizon), that is the lateral offset on the ground in
//                         camera heights up to a constant; unlike cx it does not drift as a
//                         static object comes nearer
//   toward_path           path_ground at the motion window's earliest observed box minus now:
//                         > 0 while it moves towards the ego path on the ground (0 when no box)
//   turn_side             ego_yaw * 2 (cx - 0.5): > 0 when the ego turns to the side the object
//                         is on (yaw > 0 turns left; cx < 0.5 is left), < 0 away from it
//
// ---- set "ohnbar" (2 * 12 * (1 + ohnbar_window) columns) -----------------------------------
// A 2D analogue of Ohn-Bar & Trivedi's 12 per-frame attributes (/work/shared/BASELINES.md
// section 1). Their true 3D values (KITTI tracklets: 3D centroid, distance, alpha, 3D speed,
// ego speed and heading) are not available here, so these are image-plane stand-ins. At a frame
// t where the track is observed (box b_t):
//   height          h
//   h_over_w        h_px / max(w_px, 1 px)
//   truncation      share of the box's area outside the image when it extends beyond it
//                   (unclipped boxes); else 1 when it touches the border (within 1 px: the cut
//                   share of a clipped box is unknown, as KITTI's truncated flag); else 0
//   occlusion       largest share of this box's area covered by the box (at t, observed) of
//                   another object of the clip that is lower on screen (larger y2: nearer)
//   lateral         (cx - 0.5) / max(h, 1e-3)          (stand-in for X / Z)
//   inv_height      1 / max(h, 1e-3)                   (stand-in for the distance)
//   bottom          y2
//   angle           atan2(cx - 0.5, bottom - 0.45)     (observation angle; 0.45 = the horizon)
//   speed_cx        (cx_t - cx_p) / (t - p) against the previous observed frame p < t of the
//   speed_h         track within the clip, (h_t - h_p) / (t - p); 0 when there is none
//   ego_yaw         clip.yaw_rate_deg_s / 2.2 clipped to [-5, 5] (one value per clip: a clip
//                   holds E only; the stand-in for ego speed)
//   has_ego         1 when clip.yaw_rate_deg_s != 0 (a clip holds exactly 0 when the drive has
//                   no OXTS; a measured yaw rate is never exactly 0.0), else 0
// Columns: the 12 at now (names "<attr>@0"), then at each earlier frame T-1-k, k = 1..window
// ("<attr>@-k"), where the current values stand in when the track is not observed there or
// T-1-k < 0 (as their code); then the orthonormal DCT-II of that whole vector v of length
// L = 12 * (1 + window): dct_k = s_k sum_n v_n cos(pi (n + 1/2) k / L), s_0 = sqrt(1/L),
// s_k = sqrt(2/L) ("dct_0" .. "dct_<L-1>"). Default window 10: 264 columns.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "baselines/config.h"
#include "data/types.h"

namespace toi::baselines {

struct FrameSize {  // pixels of the drive's original frames
  int width = 1242, height = 375;
};

// Rows = objects, row-major float features; labels in {0,1}; rows follow clips' order, then
// clip.objects order.
struct FeatureTable {
  std::vector<std::string> names;  // [cols]
  std::vector<float> x;            // [rows * cols]
  std::vector<int> labels;         // [rows]
  std::vector<float> weights;      // [rows] sample weight of each row in fitting (the clip's,
                                   // data.sources' weight); empty: 1 each
  int64_t rows() const { return static_cast<int64_t>(labels.size()); }
  double weight(int64_t i) const { return weights.empty() ? 1.0 : weights[static_cast<size_t>(i)]; }
  bool weighted() const;           // some weight differs from 1
  int64_t cols() const { return static_cast<int64_t>(names.size()); }
  const float* row(int64_t i) const { return x.data() + i * cols(); }
};

// The sets: "box" and "ohnbar" (above).
std::vector<std::string> feature_set_names();

// The options whose "box" set has `columns` columns: 28 the defaults, 31 with cue_features (a
// network's model.box_features says which it reads). Throws toi::Error for any other width.
BaselineConfig box_set_of_width(int columns);

// Column names of a set, in order. Throws toi::Error for an unknown set.
std::vector<std::string> feature_names(const std::string& set, const BaselineConfig& config);

// Appends one row per object of `clip` (clip.objects order). An empty table gets the set's
// names; a table with other names is an error. Throws toi::Error for an unknown set, a frame
// size <= 0, or an object whose boxes and observed differ in length or are empty.
void append_clip_features(const data::Clip& clip, FrameSize size, const std::string& set,
                          const BaselineConfig& config, FeatureTable& table);

// The table of every clip, in order. `size_of(drive_id)` gives each drive's frame size (an
// empty function: FrameSize{}, 1242 x 375). The names are set even when there is no row.
FeatureTable feature_table(const std::vector<const data::Clip*>& clips,
                           const std::function<FrameSize(const std::string& drive_id)>& size_of,
                           const std::string& set, const BaselineConfig& config);

// The orthonormal DCT-II of v (see above): [L] -> [L]. Exposed for tests.
std::vector<double> dct_ii(const std::vector<double>& v);

}  // namespace toi::baselines
