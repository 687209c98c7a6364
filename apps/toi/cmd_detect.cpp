// `toi detect`: runs an ONNX object detector (YOLOv5 / YOLOv8 / YOLOX export) over every frame of a drive
// and writes the road users it finds as MOT det.txt rows, the input of `toi track`.
#include <cstdio>
#include <map>

#include "common.h"
#include "core/error.h"
#include "core/fs.h"
#include "data/parsers.h"
#include "infer/detect_frames.h"
#include "infer/frame_source.h"

namespace toi::app {
namespace {

struct DetectArgs {
  ConfigOptions config;
  std::string detector, video, raw, out;
  bool quiet = false;
};

infer::FrameSource open_frames(const DetectArgs& args) {
  if (!args.video.empty() && !args.raw.empty()) throw Error("detect: give the frames once: --video FILE or --raw DIR");
  if (!args.video.empty()) return infer::FrameSource::open_video(args.video);
  if (!args.raw.empty()) return infer::FrameSource::open_folder(args.raw);
  throw Error("detect: give the frames: --video FILE or --raw KITTI_DRIVE_FOLDER");
}

// "car 120, person 31" (by type, alphabetical).
std::string count_text(const std::vector<data::Detection>& detections) {
  std::map<std::string, int> counts;
  for (const auto& d : detections) ++counts[d.type];
  std::string text;
  for (const auto& [type, n] : counts) text += (text.empty() ? "" : ", ") + type + " " + std::to_string(n);
  return text.empty() ? "none" : text;
}

void run_detect(const DetectArgs& args) {
  const ExperimentConfig config = args.config.resolve();
  infer::FrameSource frames = open_frames(args);
  double ms_per_frame = 0;
  const auto detections = infer::detect_frames(frames, args.detector, config.detect, !args.quiet, &ms_per_frame);
  atomic_write(args.out, data::mot_detection_rows(detections));
  std::printf("drive %s: %d frames (%dx%d), %zu detections (%s), %.1f ms/frame\n", frames.drive.id.c_str(),
              frames.drive.num_frames, frames.drive.image_width, frames.drive.image_height, detections.size(),
              count_text(detections).c_str(), ms_per_frame);
  std::printf("wrote %s\n", args.out.c_str());
}

}  // namespace

void add_detect_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "detect",
      "Run an object detector over every frame of one drive and write MOT det.txt rows\n"
      "(frame from 1, id -1, left, top, width, height, score), the input of `toi track`.\n"
      "The detector is a COCO-trained YOLOv5, YOLOv8 or YOLOX exported to ONNX (docs/inference.md), run\n"
      "through OpenCV's DNN module: letterboxed to detect.input_size, boxes mapped back to the frame,\n"
      "only the road-user classes of detect.classes kept (person bicycle car motorcycle bus truck),\n"
      "score >= detect.score_threshold, class-wise NMS at detect.nms_iou. Frames: a video file\n"
      "(--video) or a KITTI raw drive folder (--raw). Example:\n"
      "  toi detect --detector yolov8s.onnx --video drive.mp4 --out det.txt --set detect.score_threshold=0.3\n"
      "  toi detect --detector yolox_nano.onnx --raw DRIVE --out det.txt --set detect.input_size=416");
  auto args = std::make_shared<DetectArgs>();
  cmd->add_option("--detector", args->detector,
                  "ONNX detector (YOLOv5 [1, 3 x cells, 85], YOLOv8 [1, 84, cells] or YOLOX [1, cells, 85] output)")
      ->required()
      ->check(CLI::ExistingFile);
  auto* video = cmd->add_option("--video", args->video, "input video (MP4, AVI, MKV; frame f = the f-th decoded frame from 0)")
                    ->check(CLI::ExistingFile);
  cmd->add_option("--raw", args->raw, "KITTI raw drive folder (2011_09_26_drive_XXXX_sync with image_02/data)")
      ->check(CLI::ExistingDirectory)
      ->excludes(video);
  cmd->add_option("--out", args->out, "MOT det.txt to write (atomically)")->required();
  args->config.add_to(*cmd);
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  cmd->callback([args] { run_detect(*args); });
}

}  // namespace toi::app
