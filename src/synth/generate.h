#pragma once
// `toi synth`: writes a synthetic dataset laid out exactly like KITTI raw + TOI annotations,
// with lane, semantic and (optionally) flow ground truth, label provenance and statistics.
//
//   DIR/raw/2011_09_26/2011_09_26_drive_XXXX_sync/image_02/data/%010d.png   1242x375 BGR
//   DIR/raw/2011_09_26/2011_09_26_drive_XXXX_sync/image_02/timestamps.txt
//   DIR/raw/2011_09_26/2011_09_26_drive_XXXX_sync/oxts/data/%010d.txt       30 values
//   DIR/raw/2011_09_26/2011_09_26_drive_XXXX_sync/oxts/timestamps.txt
//   DIR/raw/2011_09_26/calib_cam_to_cam.txt
//   DIR/annotations/toi/XXXX.txt          frame obj_id x1 y1 x2 y2 label
//   DIR/annotations/rules/XXXX.txt        per label: the deciding rule, counterfactual labels
//                                         (data/rule_labels.h)
//   DIR/detections/XXXX.txt               simulated detector boxes, MOT det.txt (detections.h;
//                                         with config.detections.enabled)
//   DIR/lanes/XXXX/%010d.lines.txt        CULane lanes (pixels, bottom to top)
//   DIR/semantic/XXXX/%010d.png           8-bit Cityscapes train ids
//   DIR/flow/XXXX/%010d.flo               true flow frame t-1 -> t (with config.flow; t >= 1)
//   DIR/synth_labels.json                 per label: the rule that decided it; statistics
//   DIR/preview.png                       contact sheet (with GenerateOptions::preview)
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "synth/config.h"
#include "synth/labels.h"

namespace toi::synth {

// One written label and where it came from.
struct LabelRecord {
  int frame = 0;
  int obj_id = 0;
  int label = 0;  // as written (after noise)
  Rule rule = Rule::kBottomUp;
  ObjectKind kind = ObjectKind::kCar;
  bool flipped = false;  // label noise flipped the rule's decision
  bool matched = true;   // LabelDecision::matched (false: rule `none` in the side file)
  Counterfactuals counterfactual;
};

struct DriveSummary {
  std::string id;  // "0001"
  int frames = 0;
  std::vector<LabelRecord> labels;
  int longest_left_turn = 0, longest_right_turn = 0;  // frames in a row with |wu| > beta
  int straight_frames = 0;                             // frames with |wu| <= beta
};

struct RuleCount {
  int64_t decided = 0, important = 0;
};

struct SynthStats {
  int drives = 0, frames = 0;
  int64_t labels = 0, important = 0, flipped = 0;
  std::array<RuleCount, kNumRules> rules{};    // indexed by Rule
  std::array<RuleCount, 5> kinds{};            // indexed by ObjectKind
  int64_t left_frames = 0, right_frames = 0, straight_frames = 0;
  int drives_with_left_turn = 0, drives_with_right_turn = 0;  // >= 16 frames above beta
  double seconds = 0;                          // wall time of the generation
  std::vector<DriveSummary> per_drive;
};

struct GenerateOptions {
  bool preview = false;   // write DIR/preview.png
  bool progress = true;   // progress bar on stderr
};

// Generates config.drives drives of config.frames frames into `out_dir`; returns the statistics
// (also written into DIR/synth_labels.json). Deterministic for config.seed. Throws toi::Error.
SynthStats generate(const SynthConfig& config, const std::string& out_dir, const GenerateOptions& options);

SynthStats summarize(const std::vector<DriveSummary>& drives);
std::string stats_text(const SynthStats& stats);  // class balance, per rule, per kind, turns
std::string stats_json(const SynthStats& stats);  // the same, as JSON

}  // namespace toi::synth
