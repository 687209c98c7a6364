#include "track/tracker.h"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "core/assignment.h"
#include "core/box_iou.h"
#include "core/error.h"

namespace toi::track {
namespace {

template <class Keep>
std::vector<int> indices_where(size_t n, Keep keep) {
  std::vector<int> out;
  for (size_t i = 0; i < n; ++i)
    if (keep(static_cast<int>(i))) out.push_back(static_cast<int>(i));
  return out;
}

}  // namespace

double iou(const data::Box& a, const data::Box& b) {
  return box_iou_xyxy(a.x1, a.y1, a.x2, a.y2, b.x1, b.y1, b.x2, b.y2);
}

Tracker::Tracker(TrackConfig config)
    : config_(config), report_detection_(config_.report_box == "detection") {
  if (!(config_.low_score <= config_.high_score)) throw Error("track.low_score must be <= track.high_score");
  if (config_.min_hits < 1) throw Error("track.min_hits must be >= 1");
  if (config_.max_lost < 0) throw Error("track.max_lost must be >= 0");
}

void Tracker::compensate(const CameraMotion& motion) {
  if (motion.identity()) return;
  for (Track& t : tracks_) {
    warp_state(t.state, motion);
    t.detection = warp_box(t.detection, motion);
  }
}

void Tracker::reset() {
  tracks_.clear();
  frame_ = 0;
  next_id_ = 1;
}

std::vector<TrackedObject> Tracker::update(const std::vector<data::Detection>& dets) {
  ++frame_;
  // 1. Split the detections by score: high ones lead, low ones only extend tracks.
  const auto high = indices_where(dets.size(), [&](int i) { return dets[i].score >= config_.high_score; });
  const auto low = indices_where(dets.size(), [&](int i) {
    return dets[i].score >= config_.low_score && dets[i].score < config_.high_score;
  });
  // 2. Predict every track one frame ahead (a lost box stops growing, as ByteTrack's).
  for (Track& t : tracks_) {
    if (t.status != TrackStatus::kTracked) t.state.mean[7] = 0;
    kalman_predict(t.state);
  }
  std::vector<char> track_hit(tracks_.size(), 0), det_used(dets.size(), 0);
  auto take = [&](const Matches& matches) {
    for (auto [t, d] : matches) track_hit[t] = 1, det_used[d] = 1;
  };
  // 3. First association: the confirmed tracks (tracked and lost) against the high detections.
  const auto confirmed = indices_where(tracks_.size(), [&](int i) { return tracks_[i].status != TrackStatus::kTentative; });
  const Matches first = associate(confirmed, dets, high, config_.match_iou, config_.fuse_score);
  take(first);
  // 4. Second association: tracks still tracked but unmatched against the low detections.
  const auto unmatched_tracked = indices_where(tracks_.size(), [&](int i) {
    return tracks_[i].status == TrackStatus::kTracked && !track_hit[i];
  });
  const Matches second = associate(unmatched_tracked, dets, low, config_.low_match_iou, false);
  take(second);
  // 5. Tentative tracks against the high detections left over.
  const auto tentative = indices_where(tracks_.size(), [&](int i) { return tracks_[i].status == TrackStatus::kTentative; });
  const auto high_left = indices_where(dets.size(), [&](int i) { return dets[i].score >= config_.high_score && !det_used[i]; });
  const Matches third = associate(tentative, dets, high_left, config_.tentative_match_iou, config_.fuse_score);
  take(third);
  for (const Matches* m : {&first, &second, &third})
    for (auto [t, d] : *m) apply_hit(tracks_[t], dets[d]);
  // 6. Tracks without a match age, and end when tentative or lost too long.
  retire_tracks(track_hit);
  // 7. Births: high detections nobody took, confident enough to start a track.
  start_tracks(dets, indices_where(dets.size(), [&](int i) { return dets[i].score >= config_.high_score && !det_used[i]; }));
  return report();
}

// Optimal assignment of tracks (rows) to detections (columns) by cost 1 - IoU (1 - IoU x score
// when fused), pairs with IoU below min_iou excluded: the most pairs, then the least cost.
Tracker::Matches Tracker::associate(const std::vector<int>& track_rows, const std::vector<data::Detection>& dets,
                                    const std::vector<int>& det_cols, double min_iou, bool fuse_score) const {
  const int rows = static_cast<int>(track_rows.size()), cols = static_cast<int>(det_cols.size());
  std::vector<double> cost(static_cast<size_t>(rows) * cols, std::numeric_limits<double>::infinity());
  for (int r = 0; r < rows; ++r) {
    const Track& t = tracks_[track_rows[r]];
    const data::Box predicted = state_box(t.state);
    for (int c = 0; c < cols; ++c) {
      const data::Detection& d = dets[det_cols[c]];
      if (config_.class_aware && !t.type.empty() && !d.type.empty() && t.type != d.type) continue;
      const double overlap = iou(predicted, d.box);
      if (overlap < min_iou || overlap <= 0) continue;
      cost[static_cast<size_t>(r) * cols + c] = 1.0 - (fuse_score ? overlap * d.score : overlap);
    }
  }
  Matches matches;
  for (auto [r, c] : max_matching_min_cost(cost, rows, cols, 1.0)) matches.emplace_back(track_rows[r], det_cols[c]);
  return matches;
}

void Tracker::apply_hit(Track& t, const data::Detection& d) {
  kalman_update(t.state, d.box);
  ++t.hits;
  t.frames_unmatched = 0;
  t.score = d.score;
  t.detection = d.box;
  if (!d.type.empty()) t.type = d.type;
  if (t.status == TrackStatus::kLost) t.status = TrackStatus::kTracked;  // found again: same id
  if (t.status == TrackStatus::kTentative && t.hits >= config_.min_hits) {
    t.status = TrackStatus::kTracked;
    t.id = next_id_++;
  }
}

void Tracker::retire_tracks(const std::vector<char>& hit) {
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    Track& t = tracks_[i];
    if (!hit[i]) {
      ++t.frames_unmatched;
      if (t.status == TrackStatus::kTentative) continue;  // a birth must be confirmed without gaps
      t.status = TrackStatus::kLost;
      if (t.frames_unmatched > config_.max_lost) continue;
    }
    kept.push_back(std::move(t));
  }
  tracks_ = std::move(kept);
}

void Tracker::start_tracks(const std::vector<data::Detection>& dets, const std::vector<int>& unmatched) {
  for (int c : unmatched) {
    const data::Detection& d = dets[c];
    if (d.score < config_.new_track_score) continue;
    Track t;
    t.state = kalman_initiate(d.box);
    t.hits = 1;
    t.score = d.score;
    t.type = d.type;
    t.detection = d.box;
    // Confirmed at once when one hit suffices, or on the stream's first frame (as ByteTrack:
    // nothing is there yet that a first-frame box could be a duplicate of).
    if (config_.min_hits <= 1 || frame_ == 1) {
      t.status = TrackStatus::kTracked;
      t.id = next_id_++;
    }
    tracks_.push_back(std::move(t));
  }
}

std::vector<TrackedObject> Tracker::report() const {
  std::vector<TrackedObject> out;
  for (const Track& t : tracks_)
    if (t.status == TrackStatus::kTracked && t.frames_unmatched == 0)
      out.push_back({t.id, report_detection_ ? t.detection : state_box(t.state), t.score, t.type});
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.track_id < b.track_id; });
  return out;
}

std::vector<data::MotRow> track_detections(const std::vector<data::Detection>& detections,
                                           const TrackConfig& config) {
  return track_detections(detections, config, {});
}

std::vector<data::MotRow> track_detections(const std::vector<data::Detection>& detections, const TrackConfig& config,
                                           const std::vector<CameraMotion>& motions) {
  Tracker tracker(config);
  std::vector<data::MotRow> rows;
  int last = -1;
  for (const auto& d : detections) last = std::max(last, d.frame);
  std::vector<std::vector<data::Detection>> by_frame(static_cast<size_t>(last + 1));
  for (const auto& d : detections) by_frame[d.frame].push_back(d);
  for (int f = 0; f <= last; ++f) {
    if (static_cast<size_t>(f) < motions.size()) tracker.compensate(motions[f]);
    for (const auto& o : tracker.update(by_frame[f])) rows.push_back({f, o.track_id, o.box, o.score});
  }
  return rows;
}

std::string mot_track_rows(const std::vector<data::MotRow>& rows) {
  std::string out;
  char buf[160];
  for (const auto& r : rows) {
    // conf 0 marks a row to ignore in MOTChallenge files: a zero score is written as 1e-6.
    std::snprintf(buf, sizeof buf, "%d,%d,%.2f,%.2f,%.2f,%.2f,%.6f,-1,-1,-1\n", r.frame + 1, r.track_id, r.box.x1,
                  r.box.y1, r.box.width(), r.box.height(), std::max(r.conf, 1e-6));
    out += buf;
  }
  return out;
}

}  // namespace toi::track
