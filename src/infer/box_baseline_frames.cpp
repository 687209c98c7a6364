#include "infer/box_baseline_frames.h"

#include <algorithm>

#include "data/dataset.h"
#include "prep/ego_motion.h"
#include "run/explain.h"
#include "run/run_scoring.h"

namespace toi::infer {
namespace {

// The boxes file as the drive's annotation rows (label 0 where the file has none).
data::Drive drive_with_boxes(data::Drive drive, const BoxesFile& boxes) {
  drive.rows.clear();
  for (const auto& [frame, list] : boxes.frames)
    for (const auto& b : list) drive.rows.push_back({frame, b.track_id, b.box, std::max(0, b.label)});
  drive.num_frames = std::max(drive.num_frames, boxes.last_frame + 1);
  return drive;
}

}  // namespace

std::map<int, FrameResult> box_baseline_frames(const ExperimentConfig& config,
                                               const std::string& run_dir, const data::Drive& drive_in,
                                               const BoxesFile& boxes,
                                               const std::optional<eval::ScoreCalibration>& calibration) {
  const data::Drive drive = drive_with_boxes(drive_in, boxes);
  std::vector<data::Clip> clips;
  for (const auto& [frame, list] : boxes.frames)
    if (!list.empty()) clips.push_back(data::build_clip(drive, frame, config.data));
  std::vector<const data::Clip*> pointers;
  for (const auto& c : clips) pointers.push_back(&c);
  auto scored = run::score_run_clips_uncalibrated(config, run_dir, {drive}, pointers);
  run::calibrate_scores(scored, calibration);
  run::RunExplanation reasons;  // infer.reasons, for the kinds that have them (run/explain.h)
  const run::ExplainedRun explained = run::open_explained_run(config, run_dir);
  if (config.infer.reasons && run::explain_unsupported(explained).empty())
    reasons = run::explain_run_clips(explained, {drive}, pointers);

  std::map<int, FrameResult> out;
  size_t next = 0;
  for (const auto& c : clips) {
    FrameResult& r = out[c.end_frame];
    r.frame = c.end_frame;
    r.yaw_rate_deg_s = c.yaw_rate_deg_s;
    r.intention = prep::intention_class(c.yaw_rate_deg_s, config.model.beta);
    r.reason_names = reasons.names;
    for (const auto& o : c.objects) {
      ObjectScore s;
      s.track_id = o.obj_id;
      s.box = o.boxes.back();
      s.score = static_cast<float>(scored.at(next).score);
      s.important = s.score >= config.eval.threshold;
      if (!reasons.objects.empty()) {
        if (s.important) s.reason = reasons.reasons.at(next);
        for (double v : reasons.objects.at(next).cues) s.contributions.push_back(static_cast<float>(v));
      }
      ++next;
      for (const auto& b : boxes.at(c.end_frame))
        if (b.track_id == o.obj_id) s.label = b.label;
      r.objects.push_back(s);
    }
  }
  return out;
}

}  // namespace toi::infer
