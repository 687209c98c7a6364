#pragma once
// Config of the data layer: how drives become clips, and how clips are split.
#include <string>
#include <vector>

#include "core/config_fields.h"

namespace toi::data {

// One more annotation set, always in training and never scored (`data.sources`): the folds of
// `toi cv`, a drives split's test drives and a frame split's test frames all come from the
// `--annotations` folder; these drives only add training clips.
struct SourceConfig {
  std::string dir;                     // annotation folder (in a config file: relative to it)
  std::string format = "toi";          // toi | ohnbar
  std::string prefix;                  // drive ids become PREFIX + id (empty: "<format>-")
  std::string ohnbar_merge = "pchip";  // Ohn-Bar: how the subjects' ranks merge (as data.ohnbar_merge)
  int ohnbar_important_rank = 2;       // Ohn-Bar: important when the merged rank <= this
  double weight = 1.0;                 // sample weight of its objects in training (> 0)

  template <class V>
  void visit(V& v) {
    v.field("dir", dir, "annotation folder (relative to the config file naming it)");
    v.choice("format", format, {"toi", "ohnbar"}, "annotation format");
    v.field("prefix", prefix, "drive ids become PREFIX + id (empty: '<format>-')");
    v.choice("ohnbar_merge", ohnbar_merge, {"pchip", "annotated"}, "Ohn-Bar merge (as data.ohnbar_merge)");
    v.field("ohnbar_important_rank", ohnbar_important_rank, "Ohn-Bar: important when the merged rank <= this");
    v.field("weight", weight, "sample weight of its objects in training (> 0)");
  }
};

struct DataConfig {
  int clip_length = 16;            // T: frames per clip, ending at an annotated frame
  std::string format = "toi";      // annotation format: toi | ohnbar
  std::string ohnbar_merge = "pchip";  // Ohn-Bar: how the subjects' ranks merge: pchip | annotated
                                       // pchip = Ohn-Bar's code: per subject, pchip along the track
                                       // to every frame of its annotated extent, rounded, clipped
                                       // 1..3; merged by the median rounded up (towards the less
                                       // important rank). annotated = the every-10th annotated
                                       // frames only, lower median.
  int ohnbar_important_rank = 2;       // Ohn-Bar: important when the merged rank <= this. 2, since
                                       // the paper's Ohn-Bar Acc 69 with F1 53 needs a base rate pi
                                       // in 17.5 %..48.5 % (any classifier with F1 = 0.53 has
                                       // 1 - 1.774 pi <= Acc <= 1 - 0.639 pi): rank <= 2 gives
                                       // ~21 % important, rank <= 1 only ~4-5 %.
  std::string degenerate = "clamp";    // boxes with a side < min_box_px (all x2<=x1 or y2<=y1):
                                       // clamp (grow to min_box_px) | skip (drop, counted)
  double min_box_px = 1.0;             // smallest box side after clamping, pixels
  std::string split = "frames";        // frames (paper's seeded random frame split) | drives
  double train_fraction = 0.824;       // share of frames (or drives) used for training
  int split_seed = 0;                  // seed of the split
  std::vector<std::string> test_drives;  // drives split: these drive ids test (empty: by seed)
  std::string split_file;                // read the split from this file instead (empty: compute)
  std::vector<std::string> drives;       // only these drive ids are loaded (empty: every drive of
                                         // the annotation folder); nested CV's inner folds
  std::vector<SourceConfig> sources;     // more annotation sets, in training only (above)

  template <class V>
  void visit(V& v) {
    v.field("clip_length", clip_length, "T: frames per clip, ending at an annotated frame");
    v.choice("format", format, {"toi", "ohnbar"}, "annotation format");
    v.choice("ohnbar_merge", ohnbar_merge, {"pchip", "annotated"},
             "Ohn-Bar merge: pchip (Ohn-Bar's code: per subject pchip along the track to every "
             "frame of its annotated extent, rounded, clipped 1..3, median rounded up = towards "
             "the less important rank) | annotated (the every-10th annotated frames only, lower "
             "median)");
    v.field("ohnbar_important_rank", ohnbar_important_rank,
            "Ohn-Bar: important when the merged rank <= this (2: the paper's base rate)");
    v.choice("degenerate", degenerate, {"clamp", "skip"}, "policy for boxes with x2<=x1 or y2<=y1");
    v.field("min_box_px", min_box_px, "smallest box side after clamping (pixels)");
    v.choice("split", split, {"frames", "drives"}, "paper's random frame split, or by drive");
    v.field("train_fraction", train_fraction, "share of frames (or drives) for training");
    v.field("split_seed", split_seed, "seed of the split");
    v.field("test_drives", test_drives, "drives split: drive ids held out for testing");
    v.field("split_file", split_file, "read the split from this file (empty: compute it)");
    v.field("drives", drives, "load only these drive ids (empty: all of the annotation folder)");
    v.list("sources", sources,
           "more annotation sets, always in training, never scored: a list of {dir, format, prefix, "
           "ohnbar_merge, ohnbar_important_rank, weight}; --set data.sources[K].key=value sets (K = "
           "the count: adds) one, data.sources= clears them");
  }
};

}  // namespace toi::data
