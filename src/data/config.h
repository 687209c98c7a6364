#pragma once
// Config of the data layer: how drives become clips, and how clips are split.
#include <string>
#include <vector>

#include "core/config_fields.h"

namespace toi::data {

struct DataConfig {
  int clip_length = 16;            // T: frames per clip, ending at an annotated frame
  std::string format = "toi";      // annotation format: toi | ohnbar
  int ohnbar_important_rank = 1;   // Ohn-Bar: important when the median rank <= this
                                 // (lower median for an even number of votes)
  std::string degenerate = "clamp";  // boxes with a side < min_box_px (all x2<=x1 or y2<=y1):
                                   // clamp (grow to min_box_px) | skip (drop, counted)
  double min_box_px = 1.0;         // smallest box side after clamping, pixels
  std::string split = "frames";    // frames (paper's seeded random frame split) | drives
  double train_fraction = 0.824;   // share of frames (or drives) used for training
  int split_seed = 0;              // seed of the split
  std::vector<std::string> test_drives;  // drives split: these drive ids test (empty: by seed)
  std::string split_file;          // read the split from this file instead (empty: compute)

  template <class V>
  void visit(V& v) {
    v.field("clip_length", clip_length, "T: frames per clip, ending at an annotated frame");
    v.choice("format", format, {"toi", "ohnbar"}, "annotation format");
    v.field("ohnbar_important_rank", ohnbar_important_rank, "Ohn-Bar: important when median rank <= this (lower median for even vote counts)");
    v.choice("degenerate", degenerate, {"clamp", "skip"}, "policy for boxes with x2<=x1 or y2<=y1");
    v.field("min_box_px", min_box_px, "smallest box side after clamping (pixels)");
    v.choice("split", split, {"frames", "drives"}, "paper's random frame split, or by drive");
    v.field("train_fraction", train_fraction, "share of frames (or drives) for training");
    v.field("split_seed", split_seed, "seed of the split");
    v.field("test_drives", test_drives, "drives split: drive ids held out for testing");
    v.field("split_file", split_file, "read the split from this file (empty: compute it)");
  }
};

}  // namespace toi::data
