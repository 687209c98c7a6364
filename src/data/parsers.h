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

// CULane `.lines.txt`: one lane a line, `x y x y ...` pixels. A lane with fewer than 2 points
// is an error (it cannot be resampled).
std::vector<Lane> parse_culane_lines(std::string_view text, const std::string& origin);

// ---- folder readers (read files, then call the parsers) ----

// Reads every oxts/data/%010d.txt of a KITTI raw drive folder, in frame order.
std::vector<OxtsRecord> read_oxts_folder(const std::string& drive_dir);

// The median of an Ohn-Bar vote. For an even count it is the LOWER median (the smaller of
// the two middle ranks, i.e. the more important one): sorted r[0..n-1] -> r[(n-1)/2]. So an
// object is important at rank 1 when at least half of the subjects that ranked it gave 1.
int median_rank(std::vector<int> ranks);

// Ohn-Bar: combines the subjects S1..S18 under `root` for one drive ("0005") by median vote.
// File names `YYYY_MM_DD_drive_XXXX_sync*.txt` (any numeric suffix) directly in a subject
// folder; subfolders (`old/` superseded, `new/` partial copies) are ignored; two files of one
// subject for the same drive are an error; subjects without a file for the drive are skipped.
// An object is a (frame, obj_id) ranked by at least one subject; a subject who ranked it on
// several lines counts once, with its LAST line (its final answer). The box (x, y, w, h ->
// x1 y1 x2 y2) comes from the first subject (S1 first) that ranked it. Returns TOI-style rows
// sorted by (frame, obj_id): label 1 when median_rank(ranks) <= important_rank. `votes`
// (optional) receives, per (frame, obj_id), one rank per subject that ranked it.
std::vector<AnnotationRow> read_ohnbar_drive(
    const std::string& root, const std::string& drive_id, int important_rank,
    std::map<std::pair<int, int>, std::vector<int>>* votes = nullptr);

// Drive ids that have Ohn-Bar files under `root` (sorted).
std::vector<std::string> list_ohnbar_drives(const std::string& root);

}  // namespace toi::data
