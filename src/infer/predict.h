#pragma once
// `toi predict`: importance of every object of every frame of one drive, with a trained run (or
// a randomly initialised model), through the streaming estimator. Writes
//   OUT/predictions.jsonl   one JSON object per object and frame (writers.h)
//   OUT/predictions.csv     the same table as CSV
//   OUT/frame_XXXXXXXXXX.png one annotated frame (the frame with the most objects, or --png-frame)
//   OUT/config.yaml         the resolved config used
//   VIDEO.mp4               (optional) every frame annotated (draw.h), mp4v
// Bad inputs are toi::Errors raised before anything is written (atomic outputs): a boxes file
// of another drive (a frame beyond the drive, or a TOI file named after another drive), frames
// missing in the middle of the drive, a PNG that cannot be decoded (named), a track id used
// twice in one frame. Frames without boxes are scored as having no objects (they still feed
// the flow and the ring buffer), and appear in the video.
#include <string>

#include <vector>

#include "config/experiment.h"
#include "infer/prediction.h"

namespace toi::infer {

struct PredictRequest {
  std::string drive_dir;      // KITTI raw drive folder (image_02/data, oxts/data)
  std::string boxes_file;     // tracked boxes of that drive
  std::string boxes_format = "toi";  // toi | kitti-tracking
  std::string out_dir;        // tables, PNG, config
  std::string video_path;     // empty: no video
  int png_frame = -1;         // frame written as PNG (-1: the frame with the most objects)
  bool progress = true;       // progress bar on stderr
};

struct PredictSummary {
  int frames = 0;             // frames pushed
  int64_t rows = 0;           // (frame, object) scores written
  int64_t important = 0;      // of which score >= 0.5
  int64_t skipped = 0;        // objects dropped by data.degenerate = skip
  std::string jsonl, csv, png, video;  // written files
  int video_frames = 0;       // frames in the video as OpenCV reads it back
  StageTimes mean;            // mean stage times over frames with objects
  double ms_per_frame = 0;    // mean wall time of push() over all frames
  bool has_oxts = true;       // false: E = 0 at every frame
};

// Loads the model (run.h: load_model) and runs predict(). Torch-free entry point for the CLI.
PredictSummary run_predict(const std::string& run_dir, const ExperimentConfig& config,
                           const std::vector<std::string>& overrides, const PredictRequest& request);

}  // namespace toi::infer
