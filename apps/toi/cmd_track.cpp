// `toi track`: an online multi-object tracker over a detector's boxes (track/tracker.h).
#include <chrono>
#include <cstdio>
#include <set>

#include "common.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/parsers.h"
#include "track/tracker.h"

namespace toi::app {

void add_track_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "track",
      "Track a detector's boxes online (ByteTrack's two associations over a constant-velocity Kalman\n"
      "filter per track; every threshold a track.* key, `toi config --keys`) and write MOTChallenge rows\n"
      "with ids, `frame,id,left,top,width,height,score,-1,-1,-1` (frames from 1), which `toi predict\n"
      "--boxes FILE --format mot` scores and `toi track-eval` compares with a ground truth.\n"
      "A track is reported from its min_hits-th frame with a hit and only at frames it was matched.");
  auto opts = std::make_shared<ConfigOptions>();
  auto detections = std::make_shared<std::string>();
  auto format = std::make_shared<std::string>("mot");
  auto out = std::make_shared<std::string>();
  opts->add_to(*cmd);
  cmd->add_option("--detections", *detections,
                  "detections without ids: MOT det.txt (frame,-1,left,top,width,height,score,...; frames from 1)\n"
                  "or KITTI (the 17 label_02 columns then a score). Frames in time order, scores in [0, 1]")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--format", *format, "format of --detections: mot | kitti")
      ->check(CLI::IsMember({"mot", "kitti"}))
      ->capture_default_str();
  cmd->add_option("--out", *out, "tracks file to write (MOTChallenge rows, written atomically)")->required();
  cmd->callback([opts, detections, format, out] {
    const ExperimentConfig config = opts->resolve();
    const auto dets = data::parse_detections(read_file(*detections), *detections, *format);
    const auto start = std::chrono::steady_clock::now();
    const auto rows = track::track_detections(dets, config.track);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    atomic_write(*out, track::mot_track_rows(rows));
    std::set<int> ids;
    int frames = 0;
    for (const auto& r : rows) ids.insert(r.track_id);
    for (const auto& d : dets) frames = std::max(frames, d.frame + 1);
    std::printf("%zu detections over %d frames -> %zu tracked boxes in %zu tracks (%.0f frames/s)\nwrote %s\n",
                dets.size(), frames, rows.size(), ids.size(), ms > 0 ? 1000.0 * frames / ms : 0.0, out->c_str());
  });
}

}  // namespace toi::app
