#pragma once
// Dataset statistics: the paper's Table 1 columns for a set of drives (drives, annotated frames,
// objects, important objects, degenerate boxes, tracks), in total and per drive, as a readable
// table or as JSON.
#include <map>
#include <string>
#include <vector>

#include "data/types.h"

namespace toi::data {

struct DatasetCounts {
  long drives = 0;      // drives counted (1 per drive)
  long frames = 0;      // annotated frames (distinct frame numbers with at least one object)
  long objects = 0;     // annotation rows: one object at one frame
  long important = 0;   // rows with label 1
  long degenerate = 0;  // rows whose box has x2 <= x1 or y2 <= y1
  long tracks = 0;      // distinct obj_id per drive (summed over drives)
};

// What the KITTI raw folder of a drive added (only for drives with a raw folder).
struct RawCounts {
  long num_frames = 0;          // frames of the drive (images, else last annotated + 1)
  int image_width = 0;
  int image_height = 0;
  long oxts_records = 0;        // 0 when the drive has no OXTS
  double max_abs_yaw_rate_deg_s = 0;  // max |E| over the drive's frames
};

struct DatasetStats {
  DatasetCounts total;
  std::map<std::string, DatasetCounts> per_drive;  // by drive id
  std::map<std::string, RawCounts> raw;            // drives with a raw folder only
};

DatasetStats compute_stats(const std::vector<Drive>& drives);

// {"drives":..,"frames":..,"objects":..,"important":..,"degenerate":..,"tracks":..,
//  "per_drive":{"0009":{same keys},...}} ; a drive with a raw folder also has "raw_frames",
// "image_width", "image_height", "oxts_records", "max_abs_yaw_rate_deg_s". Ends with '\n'.
std::string stats_to_json(const DatasetStats& stats);

// One row per drive and a total row, aligned columns (the raw columns when any drive has one).
std::string stats_table(const DatasetStats& stats);

}  // namespace toi::data
