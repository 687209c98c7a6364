// `toi track`: an online multi-object tracker over a detector's boxes (track/tracker.h).
#include <chrono>
#include <cstdio>
#include <set>

#include <spdlog/spdlog.h>

#include "common.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/parsers.h"
#include "infer/camera_motion.h"
#include "infer/detect_frames.h"
#include "track/seqinfo.h"
#include "track/tracker.h"

namespace toi::app {
namespace {

struct TrackArgs {
  ConfigOptions config;
  std::string detections, format = "mot", detector, video, raw, out;
  double fps = 0;       // --fps; 0: track.fps, else seqinfo.ini, else the frames' rate, else 10
  int interpolate = 0;  // --interpolate N: offline gap filling of up to N frames
  bool quiet = false;
};

// The frame rate the tracker counts seconds in: --fps, else track.fps, else the seqinfo.ini
// beside a MOT det.txt (<seq>/det/det.txt -> <seq>/seqinfo.ini), else the rate of the frames of
// --video / --raw (a KITTI folder: 10), else 10. Says which.
track::TrackConfig with_frame_rate(const TrackArgs& args, track::TrackConfig config) {
  std::string source = "track.fps";
  if (args.fps > 0) {
    config.fps = args.fps, source = "--fps";
  } else if (!(config.fps > 0) && !args.detections.empty() && args.format == "mot") {
    if (const auto ini = track::seqinfo_beside(args.detections))
      config.fps = track::parse_seqinfo_fps(read_file(*ini), *ini), source = *ini;
  }
  if (!(config.fps > 0) && (!args.video.empty() || !args.raw.empty())) {
    const infer::FrameSource frames =
        args.video.empty() ? infer::FrameSource::open_folder(args.raw) : infer::FrameSource::open_video(args.video);
    config.fps = frames.fps, source = "the frames of " + (args.video.empty() ? args.raw : args.video);
  }
  if (!(config.fps > 0)) source = "default";
  config.fps = track::tracking_fps(config);
  if (!args.quiet)
    std::printf("frame rate %.4g (%s): tracks survive %d frames unmatched\n", config.fps, source.c_str(),
                track::max_lost_frames(config));
  return config;
}

// The tracker's input: a detections file, or an ONNX detector run over a video or drive folder.
std::vector<data::Detection> read_detections(const TrackArgs& args, const ExperimentConfig& config) {
  if (args.detections.empty() == args.detector.empty())
    throw Error("track: give the detections one way: --detections FILE or --detector MODEL.onnx with --video / --raw");
  if (!args.detections.empty()) return data::parse_detections(read_file(args.detections), args.detections, args.format);
  if (args.video.empty() == args.raw.empty())
    throw Error("track: --detector needs the frames: --video FILE or --raw KITTI_DRIVE_FOLDER (one of them)");
  infer::FrameSource frames =
      args.video.empty() ? infer::FrameSource::open_folder(args.raw) : infer::FrameSource::open_video(args.video);
  return infer::detect_frames(frames, args.detector, config.detect, !args.quiet);
}

// The camera's motion per frame (track.camera_motion), from the frames of --raw / --video.
std::vector<track::CameraMotion> camera_motions(const TrackArgs& args, const ExperimentConfig& config,
                                                const std::vector<data::Detection>& dets) {
  const std::string& mode = config.track.camera_motion;
  if (mode == "none") return {};
  if (args.video.empty() == args.raw.empty())
    throw Error("track: track.camera_motion=" + mode + " needs the frames: --raw KITTI_DRIVE_FOLDER or --video FILE");
  infer::FrameSource frames =
      args.video.empty() ? infer::FrameSource::open_folder(args.raw) : infer::FrameSource::open_video(args.video);
  if (mode == "frames") return infer::background_motions(frames, dets, config.prep.ego, !args.quiet);
  if (!frames.has_oxts)
    throw Error("track: track.camera_motion=yaw needs the yaw rates: a KITTI drive folder with oxts/data (--raw)");
  return infer::yaw_motions(frames.drive.yaw_rate_deg_s, frames.fps,
                            infer::focal_or_kitti(config.track.focal_px, frames.drive.image_width));
}

void run_track(const TrackArgs& args) {
  const ExperimentConfig config = args.config.resolve();
  const auto dets = read_detections(args, config);
  const auto motions = camera_motions(args, config, dets);
  const auto start = std::chrono::steady_clock::now();
  const track::TrackConfig tracking = with_frame_rate(args, config.track);
  track::TrackStats stats;
  const auto online = track::track_detections(dets, tracking, motions, &stats);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const auto rows = args.interpolate > 0 ? track::interpolate_gaps(online, args.interpolate) : online;
  if (args.interpolate > 0)
    std::printf("--interpolate %d: %zu boxes filled in track gaps (offline)\n", args.interpolate,
                rows.size() - online.size());
  atomic_write(args.out, track::mot_track_rows(rows));
  if (const std::string w = track::report_score_warning(stats, tracking); !w.empty()) spdlog::warn("{}", w);
  std::set<int> ids;
  int frames = 0;
  for (const auto& r : rows) ids.insert(r.track_id);
  for (const auto& d : dets) frames = std::max(frames, d.frame + 1);
  std::printf("%zu detections over %d frames -> %zu tracked boxes in %zu tracks (tracker: %.0f frames/s)\nwrote %s\n",
              dets.size(), frames, rows.size(), ids.size(), ms > 0 ? 1000.0 * frames / ms : 0.0, args.out.c_str());
}

}  // namespace

void add_track_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "track",
      "Track a detector's boxes online (ByteTrack's two associations over a constant-velocity Kalman\n"
      "filter per track; every threshold a track.* key, `toi config --keys`; docs/tracking.md) and write\n"
      "MOTChallenge rows with ids, `frame,id,left,top,width,height,score,-1,-1,-1` (frames from 1), which\n"
      "`toi predict --boxes FILE --format mot` scores and `toi track-eval` compares with a ground truth.\n"
      "A track is reported from its track.min_hits-th frame with a hit, and only at frames it was matched.\n"
      "Examples:\n"
      "  toi track --detections det.txt --out tracks.txt --set track.max_lost_s=2 --fps 30\n"
      "  toi track --detector yolov8s.onnx --video drive.mp4 --out tracks.txt");
  auto args = std::make_shared<TrackArgs>();
  args->config.add_to(*cmd);
  cmd->add_option("--detections", args->detections,
                  "detections without ids: MOT det.txt (frame,-1,left,top,width,height,score,...; frames from 1)\n"
                  "or KITTI (the 17 label_02 columns then a score). Frames in time order, scores in [0, 1]")
      ->check(CLI::ExistingFile);
  cmd->add_option("--format", args->format, "format of --detections: mot | kitti")
      ->check(CLI::IsMember({"mot", "kitti"}))
      ->capture_default_str();
  cmd->add_option("--detector", args->detector,
                  "instead of --detections: an ONNX detector (YOLOv5 / YOLOv8 / YOLOX, detect.*) run over --video or --raw")
      ->check(CLI::ExistingFile);
  cmd->add_option("--video", args->video, "frames of --detector, or of track.camera_motion=frames: a video file")
      ->check(CLI::ExistingFile);
  cmd->add_option("--raw", args->raw,
                  "frames of --detector, or of track.camera_motion=frames|yaw (its oxts/data): a KITTI raw drive folder")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", args->out, "tracks file to write (MOTChallenge rows, written atomically)")->required();
  cmd->add_option("--fps", args->fps,
                  "frame rate of the stream, for the per-second track.* settings (track.max_lost_s); default:\n"
                  "track.fps, else frameRate of the seqinfo.ini beside a MOT <seq>/det/det.txt, else the frame rate of --video / --raw, else 10")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--interpolate", args->interpolate,
                  "offline step after tracking: fill a track's gaps of up to N frames with linearly\n"
                  "interpolated boxes (0: off; the online output is what a stream would get)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--quiet", args->quiet, "no progress bar (--detector), no frame-rate line");
  cmd->callback([args] { run_track(*args); });
}

}  // namespace toi::app
