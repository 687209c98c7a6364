#pragma once
// What inference produces for one frame: every object's importance, the TRG gate and the
// intention used. Plain data (no LibTorch, no OpenCV): written by writers.h, drawn by draw.h.
#include <algorithm>
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "data/types.h"

namespace toi::infer {

struct ObjectScore {
  int track_id = 0;
  data::Box box;           // pixels of the original frame (after the degenerate-box policy)
  float score = 0;         // importance probability A[:, 1] in [0, 1] (calibrated: eval.calibration)
  bool important = false;  // score >= eval.threshold (0.5 by default)
  float gate_p = -1;       // TRG gate probability p; -1 when the model has no weighting gate
  float gate_pc = -1;      // p_c applied: 1 (kept) or alpha (penalised); -1 when unused
  int label = -1;          // label given with the box (TOI files), -1 when none
  // Reasons (run/explain.h, docs/reasons.md; infer.reasons): the top cue or guidance factor of
  // the model's own score (before model.smooth), "" when the object is not scored important or
  // the model has none; and every contribution, named by FrameResult::reason_names (log-odds).
  std::string reason;
  std::vector<float> contributions;
};

struct FrameResult {
  int frame = 0;                   // drive frame index
  double yaw_rate_deg_s = 0;       // E used: yaw rate at the clip's first frame, deg/s
  int intention = 0;               // +1 left (E > beta), 0 straight, -1 right (E < -beta)
  std::vector<ObjectScore> objects;  // in track-id order
  std::vector<int> skipped_tracks;   // degenerate boxes dropped by data.degenerate = skip
  std::vector<data::Lane> lanes;     // the lanes L was made of, pixels of the original frame
  std::vector<std::string> reason_names;  // what ObjectScore::contributions are of (empty: no reasons)
};

// Wall-clock milliseconds of the stages of the last push().
struct StageTimes {
  double resize_ms = 0;        // V at input size (before M, on M's thread)
  double flow_ms = 0;          // M from the previous frame (prep's flow estimator)
  double lanes_ms = 0;         // L (prep's lane detector), beside V and M
  double frame_backbone_ms = 0, flow_backbone_ms = 0, semantic_backbone_ms = 0;
  double clip_ms = 0;          // build_clip + batch builder (boxes, lanes, E as tensors)
  double roi_ms = 0;           // ROI pooling of the boxes not yet cached
  double lstm_ms = 0;          // LSTM layer-1 input projections of those ROI features
  double gather_ms = 0;        // cached features -> the clip's T-means and [N, T, 4H] projections
  double heads_ms = 0;         // ImportanceNet::heads (attention, LSTM recurrence, DISG, TRG, OIE)
  double reasons_ms = 0;       // infer.reasons: the guidance passes or the cue Shapley values
  double other_ms = 0;         // the push outside its stages (checks, history, clip, smoothing, calibration)
  double total_ms = 0;         // the whole push()
  int objects = 0;             // objects scored
  int roi_computed = 0;        // (frame, box) ROI features computed in this push
  double backbones_ms() const { return frame_backbone_ms + flow_backbone_ms + semantic_backbone_ms; }
  // The stages one after the other (resize then flow beside lanes: the longer of the two).
  double staged_ms() const {
    return std::max(resize_ms + flow_ms, lanes_ms) + backbones_ms() + clip_ms + roi_ms + lstm_ms + gather_ms +
           heads_ms + reasons_ms;
  }
};

// Every millisecond field of StageTimes by its name (Python's last_times keys), for sums, means
// and medians over pushes.
inline const std::array<std::pair<const char*, double StageTimes::*>, 14>& stage_ms_fields() {
  static const std::array<std::pair<const char*, double StageTimes::*>, 14> fields{{
      {"resize_ms", &StageTimes::resize_ms},
      {"flow_ms", &StageTimes::flow_ms},
      {"lanes_ms", &StageTimes::lanes_ms},
      {"frame_backbone_ms", &StageTimes::frame_backbone_ms},
      {"flow_backbone_ms", &StageTimes::flow_backbone_ms},
      {"semantic_backbone_ms", &StageTimes::semantic_backbone_ms},
      {"clip_ms", &StageTimes::clip_ms},
      {"roi_ms", &StageTimes::roi_ms},
      {"lstm_ms", &StageTimes::lstm_ms},
      {"gather_ms", &StageTimes::gather_ms},
      {"heads_ms", &StageTimes::heads_ms},
      {"reasons_ms", &StageTimes::reasons_ms},
      {"other_ms", &StageTimes::other_ms},
      {"total_ms", &StageTimes::total_ms},
  }};
  return fields;
}

// "left" | "straight" | "right".
std::string intention_name(int intention);

}  // namespace toi::infer
