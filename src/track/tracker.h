#pragma once
// An online multi-object tracker: ByteTrack (Zhang et al., ECCV 2022) over SORT's Kalman filter.
// Push one frame's detections, get that frame's tracked boxes with ids. Each `update` reads as
// the paper's steps: predict every track; first association of the high-score detections to the
// tracked and lost tracks by IoU and optimal assignment; second association of the low-score
// detections to the tracked ones still unmatched; tentative tracks against the high detections
// left over; births from the rest; ends of tracks lost too long. Ids come from the tracker
// instance (1, 2, ... in order of confirmation), so two streams never share a counter.
// Standard library only (core's assignment, data's box types).
#include <string>
#include <utility>
#include <vector>

#include "data/types.h"
#include "track/camera_motion.h"
#include "track/config.h"
#include "track/kalman.h"

namespace toi::track {

// One tracked box of one frame, as `update` reports it.
struct TrackedObject {
  int track_id = 0;   // >= 1, stable while the track lives
  data::Box box;      // pixels x1y1x2y2: the Kalman box after this frame's update, or the
                      // matched detection's (track.report_box)
  double score = 0;   // the matched detection's score
  std::string type;   // the matched detection's type ("" when the detector gave none)
};

enum class TrackStatus { kTentative, kTracked, kLost };

// One track's memory: its filter, its status, and the counts the tracker's rules look at.
struct Track {
  int id = 0;                 // 0 until confirmed
  KalmanState state;
  TrackStatus status = TrackStatus::kTentative;
  int hits = 0;               // frames with a matched detection
  int frames_unmatched = 0;   // frames since the last match
  double score = 0;
  std::string type;
  data::Box detection;        // the last matched detection's box
};

double iou(const data::Box& a, const data::Box& b);

class Tracker {
 public:
  explicit Tracker(TrackConfig config);

  // Consumes the next frame's detections (any order; the frame field is not read) and returns
  // the confirmed tracks matched in this frame, sorted by id. Call it once per frame, also for
  // frames without detections, so that lost tracks age.
  std::vector<TrackedObject> update(const std::vector<data::Detection>& detections);

  // Moves every track by the camera's motion from the previous frame to the next one (call it
  // before that frame's update): its filter and its last observed box (track/camera_motion.h).
  void compensate(const CameraMotion& motion);

  // Forgets every track; ids start again at 1.
  void reset();

  const std::vector<Track>& tracks() const { return tracks_; }
  int frames_seen() const { return frame_; }

 private:
  using Matches = std::vector<std::pair<int, int>>;  // (track index, detection index)
  Matches associate(const std::vector<int>& track_rows, const std::vector<data::Detection>& dets,
                    const std::vector<int>& det_cols, double min_iou, bool fuse_score) const;
  void apply_hit(Track& track, const data::Detection& detection);
  void retire_tracks(const std::vector<char>& hit);
  void start_tracks(const std::vector<data::Detection>& dets, const std::vector<int>& unmatched);
  std::vector<TrackedObject> report() const;

  TrackConfig config_;
  bool report_detection_ = false;  // track.report_box == "detection"
  std::vector<Track> tracks_;
  int frame_ = 0;    // frames consumed
  int next_id_ = 1;
};

// Runs a fresh tracker over a whole file of detections (data::parse_detections), frame by frame
// from frame 0 to the last one (frames without detections included), as a stream would. Returns
// MOT rows (0-based frames, track ids, conf = the detection score).
std::vector<data::MotRow> track_detections(const std::vector<data::Detection>& detections,
                                           const TrackConfig& config);
// The same with the camera's motion: motions[f] (frame f-1 -> f) moves every track before frame
// f's association (Tracker::compensate); frames past the end of `motions` count as still.
std::vector<data::MotRow> track_detections(const std::vector<data::Detection>& detections, const TrackConfig& config,
                                           const std::vector<CameraMotion>& motions);

// MOTChallenge rows `frame,id,left,top,width,height,conf,-1,-1,-1` (frames from 1; a conf of 0,
// which MOTChallenge readers take for "ignore this row", is written as 0.000001).
std::string mot_track_rows(const std::vector<data::MotRow>& rows);

}  // namespace toi::track
