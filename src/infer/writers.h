#pragma once
// Writers of `toi predict`'s tables: one row per object and frame, as JSON Lines and CSV.
// Columns: frame, obj_id, x1, y1, x2, y2 (original pixels), score, important, gate_p, gate_pc
// (empty / null when the model has no TRG gate), intention (left | straight | right) and the
// yaw rate E it was chosen from, label (the file's label, empty / null when none), reason (the top
// cue or guidance factor of an important object, docs/reasons.md; empty / null when none) and,
// when the model gives reasons, each contribution (log-odds): JSON "contributions": {name: value},
// CSV columns contrib_<name>.
#include <string>
#include <vector>

#include "infer/prediction.h"

namespace toi::infer {

// One JSON object a line per object (frames in order). Written atomically.
std::string to_jsonl(const std::vector<FrameResult>& frames);
void write_jsonl(const std::string& path, const std::vector<FrameResult>& frames);

// A header line and one comma-separated row per object. Written atomically.
std::string to_csv(const std::vector<FrameResult>& frames);
void write_csv(const std::string& path, const std::vector<FrameResult>& frames);

}  // namespace toi::infer
