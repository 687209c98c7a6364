// `toi predict`: importance of every object of every frame of a drive (JSONL, CSV, PNG, MP4).
#include <cstdio>
#include <iostream>

#include "common.h"
#include "core/error.h"
#include "infer/predict.h"

namespace toi::app {

void add_predict_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "predict",
      "Score every object of every frame of one drive with a trained run (or, without --run, a randomly\n"
      "initialised model of --config), frame by frame through the streaming estimator. Writes\n"
      "OUT/predictions.jsonl, OUT/predictions.csv, OUT/frame_XXXXXXXXXX.png, OUT/config.yaml and,\n"
      "with --video, an annotated MP4 (boxes red = important / green, lanes, intention, TRG gate).");
  auto opts = std::make_shared<ConfigOptions>();
  auto req = std::make_shared<infer::PredictRequest>();
  auto run = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--run", *run, "run folder of `toi train` (config.yaml + checkpoint.pt); without it: random weights")
      ->check(CLI::ExistingDirectory);
  opts->add_to(*cmd);
  cmd->add_option("--raw", req->drive_dir, "KITTI raw drive folder (2011_09_26_drive_XXXX_sync with image_02/data)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--boxes", req->boxes_file, "tracked boxes of that drive")->required()->check(CLI::ExistingFile);
  cmd->add_option("--format", req->boxes_format, "format of --boxes")
      ->check(CLI::IsMember({"toi", "kitti-tracking"}))
      ->capture_default_str();
  cmd->add_option("--out", req->out_dir, "output folder")->capture_default_str();
  cmd->add_option("--video", req->video_path, "write an annotated MP4 here (mp4v)");
  cmd->add_option("--png-frame", req->png_frame, "frame written as PNG (default: the frame with the most objects)");
  cmd->add_flag("--quiet", *quiet, "no progress bar");
  req->out_dir = "toi_predict";
  cmd->callback([opts, req, run, quiet] {
    if (!run->empty() && !opts->config_file.empty())
      throw Error("predict: --run uses the run's config.yaml; use --set to change it, not --config");
    req->progress = !*quiet;
    const ExperimentConfig config = opts->resolve();
    const auto s = infer::run_predict(*run, config, opts->overrides, *req);
    std::printf("%d frames, %lld object scores (%lld important, %lld skipped degenerate), %.1f ms/frame\n", s.frames,
                static_cast<long long>(s.rows), static_cast<long long>(s.important),
                static_cast<long long>(s.skipped), s.ms_per_frame);
    const auto& m = s.mean;
    std::printf("per frame with objects (mean ms): flow %.1f, lanes %.1f, backbones %.1f (V %.1f, M %.1f, G %.1f), "
                "ROI %.1f, LSTM %.1f, heads %.1f; %d objects\n",
                m.flow_ms, m.lanes_ms, m.backbones_ms(), m.frame_backbone_ms, m.flow_backbone_ms,
                m.semantic_backbone_ms, m.roi_ms, m.lstm_ms, m.heads_ms, m.objects);
    std::printf("wrote %s\nwrote %s\nwrote %s\n", s.jsonl.c_str(), s.csv.c_str(), s.png.c_str());
    if (!s.video.empty()) std::printf("wrote %s (%d frames)\n", s.video.c_str(), s.video_frames);
  });
}

}  // namespace toi::app
