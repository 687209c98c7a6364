#pragma once
// Config of inference: `toi predict`, the streaming estimator and the annotated video.
#include <string>

#include "core/config_fields.h"

namespace toi::infer {

struct InferConfig {
  double video_fps = 10.0;   // frame rate of the annotated MP4
  bool draw_gate = true;     // draw the TRG gate as blue (penalised) / yellow (kept) masks
  bool draw_lanes = true;    // draw the lanes used by the model
  std::string heads_precision = "fp32";  // fp32 | bf16 | int8: per-object heads in fp32, on a bf16
                                         // copy of the weights, or with their large products in int8
                                         // (model/folded_spatial.h); bf16 and int8 are faster, no
                                         // longer equal to the fp32 clip model
  bool reasons = true;       // a reason with every important object (docs/reasons.md)

  template <class V>
  void visit(V& v) {
    v.field("video_fps", video_fps, "frame rate of the annotated MP4");
    v.field("draw_gate", draw_gate, "draw the TRG gate as blue/yellow masks");
    v.field("draw_lanes", draw_lanes, "draw the lanes");
    v.choice("heads_precision", heads_precision, {"fp32", "bf16", "int8"},
             "per-object heads in fp32 (equal to the clip model), bf16 autocast, or int8 large products (faster)");
    v.field("reasons", reasons, "give each important object its reason: top cue or guidance factor (docs/reasons.md)");
  }
};

}  // namespace toi::infer
