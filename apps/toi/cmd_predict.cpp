// `toi predict`: importance of every object of every frame of a drive (JSONL, CSV, PNG, MP4).
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common.h"
#include "core/error.h"
#include "infer/predict.h"

namespace toi::app {

namespace {

// The frames, boxes and yaw-rate options (infer::PredictRequest, infer::YawRequest).
void add_input_options(CLI::App& cmd, infer::PredictRequest& req) {
  cmd.add_option("--raw", req.drive_dir, "KITTI raw drive folder (2011_09_26_drive_XXXX_sync with image_02/data)")
      ->check(CLI::ExistingDirectory);
  cmd.add_option("--video", req.video_in,
                 "input video file instead of --raw (MP4, AVI, MKV; frame f = the f-th decoded frame from 0).\n"
                 "The annotated output video is --video-out");
  cmd.add_option("--boxes", req.boxes_file, "tracked boxes of that drive (or --detections)")->check(CLI::ExistingFile);
  cmd.add_option("--detections", req.detections_file,
                 "a detector's boxes of that drive, without track ids (instead of --boxes): the online tracker\n"
                 "(track.*, `toi track`) makes tracks of them first, written to OUT/tracks.txt")
      ->check(CLI::ExistingFile);
  cmd.add_option("--detections-format", req.detections_format,
                 "format of --detections: mot (det.txt: frame,-1,left,top,width,height,score,...; frames from 1)\n"
                 "or kitti (the 17 label_02 columns then a score)")
      ->check(CLI::IsMember({"mot", "kitti"}))
      ->capture_default_str();
  cmd.add_option("--detector", req.detector_model,
                 "an ONNX detector (YOLOv5 / YOLOv8 / YOLOX export, detect.*; docs/inference.md) run over the frames\n"
                 "first, instead of --boxes or --detections; its boxes are tracked, OUT/detections.txt kept")
      ->check(CLI::ExistingFile);
  cmd.add_option("--truth", req.truth_file,
                 "TOI annotation of the drive: match the scored boxes to it (IoU >= 0.5, one to one; a missed\n"
                 "object scores 0, an unmatched box is a negative), print the AP, write OUT/truth_scores.csv")
      ->check(CLI::ExistingFile);
  cmd.add_option("--format", req.boxes_format,
                 "format of --boxes: toi (frame obj_id x1 y1 x2 y2 label), kitti-tracking (label_02),\n"
                 "mot (MOTChallenge frame,id,left,top,width,height,conf,...: frame - 1, x2 = left + width;\n"
                 "rows with conf 0 dropped)")
      ->check(CLI::IsMember({"toi", "kitti-tracking", "mot"}))
      ->capture_default_str();
  cmd.add_option("--oxts", req.yaw.oxts_dir, "yaw rate from this KITTI oxts folder (data/%010d.txt) or drive folder")
      ->check(CLI::ExistingDirectory);
  cmd.add_option("--yaw-csv", req.yaw.csv, "yaw rate from a CSV `frame,yaw_rate_deg_s` (frames 0..n-1, + = left)")
      ->check(CLI::ExistingFile);
  cmd.add_flag("--yaw-from-video", req.yaw.from_video,
               "estimate the yaw rate from the frames (background corners, essential matrix; prep.ego.*)");
  cmd.add_option("--calib", req.yaw.calib_file, "camera of --yaw-from-video: KITTI calib_cam_to_cam.txt (P_rect_02)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--focal", req.yaw.focal_px, "camera of --yaw-from-video: focal length in pixels (centre = image centre)");
}

// --video was the output video before --video-out: an old command line fails clearly.
void check_input_options(const infer::PredictRequest& req) {
  if (!req.video_in.empty() && !req.drive_dir.empty())
    throw Error("predict: --raw and --video both give the frames. --video is the input video; the annotated "
                "output video is --video-out (it was --video before)");
  if (!req.video_in.empty() && !std::filesystem::exists(req.video_in))
    throw Error(req.video_in, 0,
                "input video not found (--video is the input video; write the annotated one with --video-out)");
  if (req.video_in.empty() && req.drive_dir.empty())
    throw Error("predict: give the frames: --raw DRIVE_FOLDER or --video FILE");
  if (!req.boxes_file.empty() + !req.detections_file.empty() + !req.detector_model.empty() != 1)
    throw Error("predict: give the boxes one way: --boxes FILE (tracked), --detections FILE or --detector MODEL.onnx "
                "(tracked here first)");
}

}  // namespace

void add_predict_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "predict",
      "Score every object of every frame of one drive with a trained run (or, without --run, a randomly\n"
      "initialised model of --config), frame by frame through the streaming estimator. Writes\n"
      "OUT/predictions.jsonl, OUT/predictions.csv, OUT/frame_XXXXXXXXXX.png, OUT/config.yaml and,\n"
      "with --video-out, an annotated MP4 (boxes red = important / green, lanes, intention, TRG gate).\n"
      "Frames: a KITTI raw drive folder (--raw) or a video file (--video). Boxes: tracked (--boxes), a\n"
      "detector's (--detections) or an ONNX detector's (--detector), tracked here first (track.*,\n"
      "OUT/tracks.txt). Yaw rate E: the folder's\n"
      "oxts/data, or --oxts DIR, --yaw-csv FILE, --yaw-from-video (with --calib or --focal), else 0.");
  auto opts = std::make_shared<ConfigOptions>();
  auto req = std::make_shared<infer::PredictRequest>();
  req->precision = "auto";  // the library default is "config"
  auto run = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--run", *run, "run folder of `toi train` (config.yaml + checkpoint.pt); without it: random weights")
      ->check(CLI::ExistingDirectory);
  opts->add_to(*cmd);
  add_input_options(*cmd, *req);
  cmd->add_option("--out", req->out_dir, "output folder")->capture_default_str();
  cmd->add_option("--video-out", req->video_out, "write an annotated MP4 here (mp4v)");
  cmd->add_option("--png-frame", req->png_frame, "frame written as PNG (default: the frame with the most objects)");
  cmd->add_option("--precision", req->precision,
                  "auto: the fastest this CPU and run support (int8 backbones when RUN holds "
                  "int8_calibration.json from `toi calibrate`; int8 heads where the CPU has VNNI, else bf16 heads "
                  "where it has native bf16); fp32: equal to the clip model; bf16; int8 (backbones and heads); "
                  "config: model.precision and infer.heads_precision")
      ->check(CLI::IsMember({"auto", "config", "fp32", "bf16", "int8"}))
      ->capture_default_str();
  cmd->add_flag("--quiet", *quiet, "no progress bar");
  req->out_dir = "toi_predict";
  cmd->callback([opts, req, run, quiet] {
    check_input_options(*req);
    if (!run->empty() && !opts->config_file.empty())
      throw Error("predict: --run uses the run's config.yaml; use --set to change it, not --config");
    req->progress = !*quiet;
    const ExperimentConfig config = opts->resolve();
    const auto s = infer::run_predict(*run, config, opts->overrides, *req);
    std::printf("drive %s, yaw rate from %s\n", s.drive_id.c_str(), s.yaw_source.c_str());
    std::printf("%d frames, %lld object scores (%lld important, %lld skipped degenerate), %.1f ms/frame\n", s.frames,
                static_cast<long long>(s.rows), static_cast<long long>(s.important),
                static_cast<long long>(s.skipped), s.ms_per_frame);
    const auto& m = s.mean;
    std::printf("per frame with objects (mean ms): flow %.1f, lanes %.1f, backbones %.1f (V %.1f, M %.1f, G %.1f), "
                "ROI %.1f, LSTM %.1f, gather %.1f, heads %.1f, reasons %.1f, other %.1f; %d objects\n",
                m.flow_ms, m.lanes_ms, m.backbones_ms(), m.frame_backbone_ms, m.flow_backbone_ms,
                m.semantic_backbone_ms, m.roi_ms, m.lstm_ms, m.gather_ms, m.heads_ms, m.reasons_ms, m.other_ms,
                m.objects);
    std::printf("wrote %s\nwrote %s\nwrote %s\n", s.jsonl.c_str(), s.csv.c_str(), s.png.c_str());
    if (!s.detections.empty()) std::printf("wrote %s\n", s.detections.c_str());
    if (!s.tracks.empty()) std::printf("wrote %s (%d tracks)\n", s.tracks.c_str(), s.tracks_made);
    if (s.truth_ap >= 0)
      std::printf("against %s: AP %.1f over %lld objects (%lld missed, %lld unmatched boxes)%s%s\n",
                  req->truth_file.c_str(), 100 * s.truth_ap, static_cast<long long>(s.truth_objects),
                  static_cast<long long>(s.truth_missed), static_cast<long long>(s.truth_false_alarms),
                  s.truth_csv.empty() ? "" : ", wrote ", s.truth_csv.c_str());
    if (!s.video.empty()) std::printf("wrote %s (%d frames)\n", s.video.c_str(), s.video_frames);
  });
}

}  // namespace toi::app
