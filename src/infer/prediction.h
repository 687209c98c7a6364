#pragma once
// What inference produces for one frame: every object's importance, the TRG gate and the
// intention used. Plain data (no LibTorch, no OpenCV): written by writers.h, drawn by draw.h.
#include <string>
#include <vector>

#include "data/types.h"

namespace toi::infer {

struct ObjectScore {
  int track_id = 0;
  data::Box box;           // pixels of the original frame (after the degenerate-box policy)
  float score = 0;         // importance probability A[:, 1] in [0, 1]
  bool important = false;  // score >= 0.5
  float gate_p = -1;       // TRG gate probability p; -1 when the model has no weighting gate
  float gate_pc = -1;      // p_c applied: 1 (kept) or alpha (penalised); -1 when unused
  int label = -1;          // label given with the box (TOI files), -1 when none
};

struct FrameResult {
  int frame = 0;                   // drive frame index
  double yaw_rate_deg_s = 0;       // E used: yaw rate at the clip's first frame, deg/s
  int intention = 0;               // +1 left (E > beta), 0 straight, -1 right (E < -beta)
  std::vector<ObjectScore> objects;  // in track-id order
  std::vector<int> skipped_tracks;   // degenerate boxes dropped by data.degenerate = skip
};

// "left" | "straight" | "right".
std::string intention_name(int intention);

}  // namespace toi::infer
