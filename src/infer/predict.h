#pragma once
// `toi predict`: importance of every object of every frame of one drive, with a trained run (or
// a randomly initialised model), through the streaming estimator. Writes
//   OUT/predictions.jsonl   one JSON object per object and frame (writers.h)
//   OUT/predictions.csv     the same table as CSV
//   OUT/frame_XXXXXXXXXX.png one annotated frame (the frame with the most objects, or --png-frame)
//   OUT/config.yaml         the resolved config used
//   VIDEO.mp4               (optional) every frame annotated (draw.h), mp4v
// The frames come from a KITTI raw drive folder or a video file (frame_source.h), the yaw rate
// from OXTS, a CSV or the video itself (yaw_source.h), the boxes from a TOI, KITTI tracking or
// MOTChallenge file (boxes_file.h), or from a detector's boxes that the online tracker turns
// into tracks first (track/tracker.h; OUT/tracks.txt).
// Bad inputs are toi::Errors raised before anything is written (atomic outputs): a boxes file
// of another drive (a frame beyond the drive, or a TOI file named after another drive), frames
// missing in the middle of the drive, a PNG that cannot be decoded (named), a track id used
// twice in one frame. Frames without boxes are scored as having no objects (they still feed
// the flow and the ring buffer), and appear in the video.
#include <string>

#include <vector>

#include "config/experiment.h"
#include "infer/prediction.h"
#include "infer/yaw_source.h"

namespace toi::infer {

struct PredictRequest {
  std::string drive_dir;      // KITTI raw drive folder (image_02/data, oxts/data), or
  std::string video_in;       // a video file (frame f = its f-th decoded frame, from 0)
  std::string boxes_file;     // tracked boxes of that drive, or
  std::string boxes_format = "toi";  // toi | kitti-tracking | mot
  std::string detections_file;  // a detector's boxes without ids, tracked first (track.*)
  std::string detections_format = "mot";  // mot (det.txt) | kitti (label_02 columns + score)
  std::string detector_model; // or an ONNX detector run over the frames first (detect.*), then tracked
  std::string truth_file;     // optional TOI annotation of the drive: the scores are matched to
                              // it by IoU >= 0.5 (eval/box_matching.h) and summarised as AP
  YawRequest yaw;             // where E comes from (default: the folder's OXTS, else 0)
  std::string out_dir;        // tables, PNG, config; empty: none written (results only)
  std::string video_out;      // annotated MP4; empty: no video
  int png_frame = -1;         // frame written as PNG (-1: the frame with the most objects)
  bool progress = true;       // progress bar on stderr
  bool keep_results = false;  // return every frame's result in PredictSummary::results
  std::string precision = "config";  // infer/precision.h: auto | config | fp32 | bf16 | int8 (`toi predict`: auto)
};

struct PredictSummary {
  int frames = 0;             // frames pushed
  int64_t rows = 0;           // (frame, object) scores written
  int64_t important = 0;      // of which score >= eval.threshold
  int64_t skipped = 0;        // objects dropped by data.degenerate = skip
  std::string jsonl, csv, png, video;  // written files
  int video_frames = 0;       // frames in the video as OpenCV reads it back
  StageTimes mean;            // mean stage times over frames with objects
  double ms_per_frame = 0;    // mean wall time of push() over all frames
  bool has_oxts = true;       // false: E = 0 at every frame (no yaw source)
  std::string yaw_source;     // yaw_source.h: YawRates::source
  std::string drive_id;       // the drive's id (folder or video name)
  std::vector<FrameResult> results;  // with keep_results: every frame, in order
  std::string tracks;         // with detections: OUT/tracks.txt (MOT rows with the tracker's ids)
  std::string detections;     // with a detector: OUT/detections.txt (what it found, MOT det.txt)
  int tracks_made = 0;        // with detections: distinct track ids
  std::string truth_csv;      // with truth_file: OUT/truth_scores.csv (eval's scores CSV)
  double truth_ap = -1;       // with truth_file: AP of the matched scores (-1: not computed)
  int64_t truth_objects = 0, truth_missed = 0, truth_false_alarms = 0;
};

// Loads the model (run.h: load_model) and runs predict(). Torch-free entry point for the CLI.
PredictSummary run_predict(const std::string& run_dir, const ExperimentConfig& config,
                           const std::vector<std::string>& overrides, const PredictRequest& request);

}  // namespace toi::infer
