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

// TOI: `frame obj_id x1 y1 x2 y2 label` (7 columns; label 0 or 1; frame >= 0).
std::vector<AnnotationRow> parse_toi(std::string_view text, const std::string& origin);

// Ohn-Bar: `frame obj_id x y w h rank` (7 columns; rank 1, 2 or 3).
std::vector<OhnBarRow> parse_ohnbar(std::string_view text, const std::string& origin);

// One KITTI raw OXTS file: one line of exactly 30 numbers.
OxtsRecord parse_oxts(std::string_view text, const std::string& origin);

// KITTI `timestamps.txt`: `YYYY-MM-DD HH:MM:SS.fffffffff` a line -> seconds since the first.
std::vector<double> parse_timestamps(std::string_view text, const std::string& origin);

// KITTI tracking label_02: 17 columns; DontCare rows are dropped.
std::vector<TrackingRow> parse_kitti_tracking(std::string_view text, const std::string& origin);

// CULane `.lines.txt`: one lane a line, `x y x y ...` pixels. A lane with fewer than 2 points
// is an error (it cannot be resampled).
std::vector<Lane> parse_culane_lines(std::string_view text, const std::string& origin);

// ---- folder readers (read files, then call the parsers) ----

// Reads every oxts/data/%010d.txt of a KITTI raw drive folder, in frame order.
std::vector<OxtsRecord> read_oxts_folder(const std::string& drive_dir);

// Ohn-Bar: combines the subjects S1..S18 under `root` for one drive ("0005") by median vote.
// File names `2011_09_26_drive_XXXX_sync*.txt` (any numeric suffix); `old/` folders ignored;
// subjects without a file for the drive are skipped. Returns TOI-style rows: label 1 when the
// median rank <= important_rank. `votes` (optional) receives, per (frame, obj_id), the ranks.
std::vector<AnnotationRow> read_ohnbar_drive(
    const std::string& root, const std::string& drive_id, int important_rank,
    std::map<std::pair<int, int>, std::vector<int>>* votes = nullptr);

// Drive ids that have Ohn-Bar files under `root` (sorted).
std::vector<std::string> list_ohnbar_drives(const std::string& root);

}  // namespace toi::data
