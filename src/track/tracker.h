#pragma once
// An online multi-object tracker: ByteTrack (Zhang et al., ECCV 2022) over SORT's Kalman filter.
// Push one frame's detections, get that frame's tracked boxes with ids. Each `update` reads as
// the paper's steps: predict every track; first association of the high-score detections to the
// tracked and lost tracks by IoU and optimal assignment; second association of the low-score
// detections to the tracked ones still unmatched; tentative tracks against the high detections
// left over; births from the rest; ends of tracks lost too long. Ids come from the tracker
// instance (1, 2, ... in order of confirmation), so two streams never share a counter.
// Standard library only (core's assignment, data's box types).
#include <array>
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

// What `update` reported over a stream: the confirmed tracks matched in a frame, and how many of
// those the report threshold (track.report_score, track.report_quantile) kept back.
struct TrackStats {
  long matched = 0;          // (track, frame) pairs that could be reported
  long hidden_by_score = 0;  // of them, not reported: the detection's score < track.report_score,
                             // or below track.report_quantile of the scores seen
};

// The quantiles of every detection score a stream has shown: a histogram of 1,000 bins over
// [0, 1] (scores outside it are clamped), so a long stream costs no more memory than a short one.
class ScoreQuantile {
 public:
  void add(double score);
  // The lower edge of the bin where the share q of the scores seen is reached (0 when none yet).
  double quantile(double q) const;

 private:
  std::array<long, 1000> bins_{};
  long count_ = 0;
};

// One track's memory: its filter, its status, and the counts the tracker's rules look at.
struct Track {
  int id = 0;                 // 0 until confirmed
  KalmanState state;
  TrackStatus status = TrackStatus::kTentative;
  int hits = 0;               // frames with a matched detection
  int frames_unmatched = 0;   // frames since the last match
  int streak = 0;             // frames with a hit in a row, up to this one
  bool found_again = false;   // matched again after being lost (track.refind_hits applies)
  double score = 0;           // the last matched detection's
  double score_sum = 0;       // of every matched detection's score (births included)
  std::string type;
  data::Box detection;        // the last matched detection's box (its last observation)
  KalmanState observed_state;  // the filter right after the last match (track.oc_reupdate restarts here)
  std::vector<std::pair<int, data::Box>> observations;  // (frame, box) of the last matches, newest last
  std::array<double, 2> direction{};  // unit vector of the observed motion (track.oc_direction_weight)
  bool has_direction = false;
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
  // before that frame's update): its filter, its last observed box and state, the observations
  // OC-SORT's direction uses and that direction (track/camera_motion.h).
  void compensate(const CameraMotion& motion);

  // Forgets every track; ids start again at 1.
  void reset();

  const std::vector<Track>& tracks() const { return tracks_; }
  const TrackStats& stats() const { return stats_; }
  int frames_seen() const { return frame_; }

 private:
  using Matches = std::vector<std::pair<int, int>>;  // (track index, detection index)
  // How a track's box is compared with the detections in one association.
  enum class Against { kPrediction, kPredictionAndDirection, kLastObservation };
  Matches associate(const std::vector<int>& track_rows, const std::vector<data::Detection>& dets,
                    const std::vector<int>& det_cols, double min_iou, bool fuse_score,
                    Against against = Against::kPrediction) const;
  Matches recover(const std::vector<data::Detection>& dets, const std::vector<char>& track_hit,
                  const std::vector<char>& det_used) const;
  double direction_bonus(const Track& track, const data::Detection& detection) const;
  void apply_hit(Track& track, const data::Detection& detection);
  void reupdate_over_gap(Track& track, const data::Box& box) const;
  void remember_observation(Track& track, const data::Box& box) const;
  void retire_tracks(const std::vector<char>& hit);
  void start_tracks(const std::vector<data::Detection>& dets, const std::vector<int>& unmatched);
  struct ReportThreshold {
    double min_score = 0;  // a match scoring below is kept back ...
    double keep_mean = 0;  // ... unless its track's earlier matches scored this on average
  };
  ReportThreshold report_threshold(const std::vector<data::Detection>& dets);
  static bool below_threshold(const Track& track, const ReportThreshold& threshold);
  std::vector<TrackedObject> report(const ReportThreshold& threshold);

  TrackConfig config_;
  bool report_detection_ = false;  // track.report_box == "detection"
  int max_lost_frames_ = 0;        // track.max_lost_s x the frame rate, or track.max_lost
  KalmanNoise noise_;              // track.measurement_noise, track.noise_fps at the frame rate
  std::vector<Track> tracks_;
  TrackStats stats_;
  ScoreQuantile scores_seen_;  // track.report_quantile
  int frame_ = 0;    // frames consumed
  int next_id_ = 1;
};

// The frame rate a config tracks at: track.fps when > 0, else 10 (KITTI's).
double tracking_fps(const TrackConfig& config);
// Frames a confirmed track survives unmatched: round(max_lost_s x fps) when max_lost_s > 0, else
// track.max_lost.
int max_lost_frames(const TrackConfig& config);
// The Kalman noise a config tracks with: ByteTrack's weights, the measurement std x
// track.measurement_noise, the aspect's from track.aspect_noise / aspect_measurement_noise,
// scaled from track.noise_fps to the frame rate when noise_fps > 0.
KalmanNoise kalman_noise(const TrackConfig& config);

// Runs a fresh tracker over a whole file of detections (data::parse_detections), frame by frame
// from frame 0 to the last one (frames without detections included), as a stream would. Returns
// MOT rows (0-based frames, track ids, conf = the detection score).
std::vector<data::MotRow> track_detections(const std::vector<data::Detection>& detections,
                                           const TrackConfig& config);
// The same with the camera's motion: motions[f] (frame f-1 -> f) moves every track before frame
// f's association (Tracker::compensate); frames past the end of `motions` count as still.
std::vector<data::MotRow> track_detections(const std::vector<data::Detection>& detections, const TrackConfig& config,
                                           const std::vector<CameraMotion>& motions, TrackStats* stats = nullptr);

// A warning when the report threshold kept back most of a stream's matched boxes (at least half,
// and at least 10), naming both keys and how to lower them: an absolute track.report_score in
// another detector's score scale can hide most of its tracks. Empty otherwise.
std::string report_score_warning(const TrackStats& stats, const TrackConfig& config);

// Offline step after tracking: a track's gaps of up to max_gap frames filled with boxes linearly
// interpolated between the matches on either side (conf = the lower of the two scores). Rows come
// back sorted by frame, then id; max_gap <= 0 returns them unchanged (sorted).
std::vector<data::MotRow> interpolate_gaps(std::vector<data::MotRow> rows, int max_gap);

// MOTChallenge rows `frame,id,left,top,width,height,conf,-1,-1,-1` (frames from 1; a conf of 0,
// which MOTChallenge readers take for "ignore this row", is written as 0.000001).
std::string mot_track_rows(const std::vector<data::MotRow>& rows);

}  // namespace toi::track
