#include "track/tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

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

data::Box lerp_box(const data::Box& a, const data::Box& b, double t) {
  auto mix = [t](float u, float v) { return static_cast<float>(u + (v - u) * t); };
  return data::Box{mix(a.x1, b.x1), mix(a.y1, b.y1), mix(a.x2, b.x2), mix(a.y2, b.y2)};
}

// Unit vector from the centre of a to the centre of b; false when they share a centre.
bool centre_direction(const data::Box& a, const data::Box& b, std::array<double, 2>& out) {
  const double dx = (b.x1 + b.x2 - a.x1 - a.x2) / 2.0, dy = (b.y1 + b.y2 - a.y1 - a.y2) / 2.0;
  const double norm = std::hypot(dx, dy);
  if (!(norm > 1e-6)) return false;
  out = {dx / norm, dy / norm};
  return true;
}

// OC-SORT's k_previous_obs: the observation delta frames before `frame`, or the nearest later one
// (the oldest kept when none is that old).
const data::Box* previous_observation(const Track& t, int frame, int delta) {
  if (t.observations.empty()) return nullptr;
  for (const auto& [f, box] : t.observations)
    if (f >= frame - delta) return &box;
  return &t.observations.back().second;
}

}  // namespace

double tracking_fps(const TrackConfig& config) { return config.fps > 0 ? config.fps : 10.0; }

int max_lost_frames(const TrackConfig& config) {
  if (!(config.max_lost_s > 0)) return config.max_lost;
  return static_cast<int>(std::lround(config.max_lost_s * tracking_fps(config)));
}

void ScoreQuantile::add(double score) {
  const int bin = static_cast<int>(std::clamp(score, 0.0, 1.0) * bins_.size());
  ++bins_[std::min(bin, static_cast<int>(bins_.size()) - 1)];
  ++count_;
}

double ScoreQuantile::quantile(double q) const {
  if (count_ == 0) return 0;
  const double wanted = q * static_cast<double>(count_);
  long below = 0;
  for (size_t b = 0; b < bins_.size(); ++b) {
    if (static_cast<double>(below + bins_[b]) > wanted) return static_cast<double>(b) / bins_.size();
    below += bins_[b];
  }
  return 1.0;
}

KalmanNoise kalman_noise(const TrackConfig& config) {
  KalmanNoise noise;
  noise.measurement *= config.measurement_noise;
  noise.aspect = config.aspect_noise;
  noise.aspect_measurement = config.aspect_measurement_noise;
  return config.noise_fps > 0 ? noise.scaled_to(tracking_fps(config), config.noise_fps) : noise;
}

double iou(const data::Box& a, const data::Box& b) {
  return box_iou_xyxy(a.x1, a.y1, a.x2, a.y2, b.x1, b.y1, b.x2, b.y2);
}

Tracker::Tracker(TrackConfig config)
    : config_(config), report_detection_(config_.report_box == "detection") {
  if (!(config_.low_score <= config_.high_score)) throw Error("track.low_score must be <= track.high_score");
  if (config_.min_hits < 1) throw Error("track.min_hits must be >= 1");
  if (config_.max_lost < 0) throw Error("track.max_lost must be >= 0");
  if (config_.refind_hits < 1) throw Error("track.refind_hits must be >= 1");
  if (config_.oc_direction_delta < 1) throw Error("track.oc_direction_delta must be >= 1");
  if (!(config_.measurement_noise > 0)) throw Error("track.measurement_noise must be > 0");
  if (!(config_.aspect_noise > 0) || !(config_.aspect_measurement_noise > 0))
    throw Error("track.aspect_noise and track.aspect_measurement_noise must be > 0");
  if (!(config_.report_quantile >= 0 && config_.report_quantile < 1))
    throw Error("track.report_quantile must be in [0, 1) (0: off)");
  if (!(config_.report_keep_quantile >= 0 && config_.report_keep_quantile < 1))
    throw Error("track.report_keep_quantile must be in [0, 1) (0: off)");
  if (!(config_.report_always_score >= 0 && config_.report_always_score <= 1))
    throw Error("track.report_always_score must be in [0, 1] (0: off)");
  if (config_.noise_fps < 0) throw Error("track.noise_fps must be >= 0 (0: per frame)");
  max_lost_frames_ = max_lost_frames(config_);
  noise_ = kalman_noise(config_);
}

void Tracker::compensate(const CameraMotion& motion) {
  if (motion.identity()) return;
  for (Track& t : tracks_) {
    warp_state(t.state, motion);
    warp_state(t.observed_state, motion);
    t.detection = warp_box(t.detection, motion);
    for (auto& [frame, box] : t.observations) box = warp_box(box, motion);  // into this frame's pixels
    if (t.has_direction) {  // the observed direction turns with the image
      const double dx = motion.a11 * t.direction[0] + motion.a12 * t.direction[1];
      const double dy = motion.a21 * t.direction[0] + motion.a22 * t.direction[1];
      const double norm = std::hypot(dx, dy);
      if (norm > 0) t.direction = {dx / norm, dy / norm};
    }
  }
}

void Tracker::reset() {
  tracks_.clear();
  stats_ = {};
  scores_seen_ = {};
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
    kalman_predict(t.state, noise_);
  }
  std::vector<char> track_hit(tracks_.size(), 0), det_used(dets.size(), 0);
  auto take = [&](const Matches& matches) {
    for (auto [t, d] : matches) track_hit[t] = 1, det_used[d] = 1;
  };
  // 3. First association: the confirmed tracks (tracked and lost) against the high detections.
  const auto confirmed = indices_where(tracks_.size(), [&](int i) { return tracks_[i].status != TrackStatus::kTentative; });
  const Against first_against =
      config_.oc_direction_weight != 0 ? Against::kPredictionAndDirection : Against::kPrediction;
  const Matches first = associate(confirmed, dets, high, config_.match_iou, config_.fuse_score, first_against);
  take(first);
  // 4. Second association: tracks still tracked but unmatched against the low detections.
  const auto unmatched_tracked = indices_where(tracks_.size(), [&](int i) {
    return tracks_[i].status == TrackStatus::kTracked && !track_hit[i];
  });
  const Matches second = associate(unmatched_tracked, dets, low, config_.low_match_iou, false);
  take(second);
  // 4b. OC-SORT's recovery: confirmed tracks still unmatched, by their last observed box, against
  // the high detections left (a track that drifted while lost is found where it was last seen).
  const Matches recovered = config_.oc_recovery ? recover(dets, track_hit, det_used) : Matches{};
  take(recovered);
  // 5. Tentative tracks against the high detections left over.
  const auto tentative = indices_where(tracks_.size(), [&](int i) { return tracks_[i].status == TrackStatus::kTentative; });
  const auto high_left = indices_where(dets.size(), [&](int i) { return dets[i].score >= config_.high_score && !det_used[i]; });
  const Matches third = associate(tentative, dets, high_left, config_.tentative_match_iou, config_.fuse_score);
  take(third);
  for (const Matches* m : {&first, &second, &recovered, &third})
    for (auto [t, d] : *m) apply_hit(tracks_[t], dets[d]);
  // 6. Tracks without a match age, and end when tentative or lost too long.
  retire_tracks(track_hit);
  // 7. Births: high detections nobody took, confident enough to start a track.
  start_tracks(dets, indices_where(dets.size(), [&](int i) { return dets[i].score >= config_.high_score && !det_used[i]; }));
  return report(report_threshold(dets));
}

// Confirmed tracks still unmatched against the high detections still free, by IoU (>= match_iou)
// with each track's last observed box.
Tracker::Matches Tracker::recover(const std::vector<data::Detection>& dets, const std::vector<char>& track_hit,
                                  const std::vector<char>& det_used) const {
  const auto unmatched = indices_where(tracks_.size(), [&](int i) {
    return tracks_[i].status != TrackStatus::kTentative && !track_hit[i];
  });
  const auto high_free = indices_where(dets.size(), [&](int i) { return dets[i].score >= config_.high_score && !det_used[i]; });
  return associate(unmatched, dets, high_free, config_.match_iou, false, Against::kLastObservation);
}

// Optimal assignment of tracks (rows) to detections (columns) by cost 1 - IoU (1 - IoU x score
// when fused; minus OC-SORT's direction term with kPredictionAndDirection), pairs with IoU below
// min_iou excluded: the most pairs, then the least cost. The IoU is with the track's predicted box,
// or with its last observed one (kLastObservation).
Tracker::Matches Tracker::associate(const std::vector<int>& track_rows, const std::vector<data::Detection>& dets,
                                    const std::vector<int>& det_cols, double min_iou, bool fuse_score,
                                    Against against) const {
  const int rows = static_cast<int>(track_rows.size()), cols = static_cast<int>(det_cols.size());
  std::vector<double> cost(static_cast<size_t>(rows) * cols, std::numeric_limits<double>::infinity());
  for (int r = 0; r < rows; ++r) {
    const Track& t = tracks_[track_rows[r]];
    const data::Box reference = against == Against::kLastObservation ? t.detection : state_box(t.state);
    for (int c = 0; c < cols; ++c) {
      const data::Detection& d = dets[det_cols[c]];
      if (config_.class_aware && !t.type.empty() && !d.type.empty() && t.type != d.type) continue;
      const double overlap = iou(reference, d.box);
      if (overlap < min_iou || overlap <= 0) continue;
      double pair_cost = 1.0 - (fuse_score ? overlap * d.score : overlap);
      if (against == Against::kPredictionAndDirection) pair_cost -= direction_bonus(t, d);
      cost[static_cast<size_t>(r) * cols + c] = pair_cost;
    }
  }
  Matches matches;
  const double max_cost = 1.0 + std::fabs(config_.oc_direction_weight);  // every gated pair is admissible
  for (auto [r, c] : max_matching_min_cost(cost, rows, cols, max_cost)) matches.emplace_back(track_rows[r], det_cols[c]);
  return matches;
}

// OC-SORT's momentum term: weight x score x (pi/2 - angle) / pi, the angle between the track's
// observed direction and the direction from its observation oc_direction_delta frames back to
// the detection; in [-weight/2, weight/2] x score, 0 for a track without a direction yet.
double Tracker::direction_bonus(const Track& t, const data::Detection& d) const {
  if (!t.has_direction) return 0;
  const data::Box* from = previous_observation(t, frame_, config_.oc_direction_delta);
  std::array<double, 2> to_detection{};
  if (from == nullptr || !centre_direction(*from, d.box, to_detection)) return 0;
  const double cosine = std::clamp(t.direction[0] * to_detection[0] + t.direction[1] * to_detection[1], -1.0, 1.0);
  const double pi = std::acos(-1.0);
  return config_.oc_direction_weight * d.score * (pi / 2 - std::acos(cosine)) / pi;
}

void Tracker::apply_hit(Track& t, const data::Detection& d) {
  if (config_.oc_reupdate && t.frames_unmatched > 0 && t.status != TrackStatus::kTentative)
    reupdate_over_gap(t, d.box);
  else
    kalman_update(t.state, d.box, noise_);
  t.observed_state = t.state;
  remember_observation(t, d.box);
  ++t.hits;
  t.streak = t.frames_unmatched > 0 ? 1 : t.streak + 1;
  if (t.frames_unmatched > 0 && t.status == TrackStatus::kLost) t.found_again = true;
  t.frames_unmatched = 0;
  t.score = d.score;
  t.score_sum += d.score;
  t.detection = d.box;
  if (!d.type.empty()) t.type = d.type;
  if (t.status == TrackStatus::kLost) t.status = TrackStatus::kTracked;  // found again: same id
  if (t.status == TrackStatus::kTentative && t.hits >= config_.min_hits) {
    t.status = TrackStatus::kTracked;
    t.id = next_id_++;
  }
}

// OC-SORT's re-update: back to the filter of the last match, then one predict and update per
// frame of the gap on boxes linearly interpolated from the last observation to `box`, and the
// update with `box` itself: the velocity learns the motion over the gap instead of the drift.
void Tracker::reupdate_over_gap(Track& t, const data::Box& box) const {
  const int gap = t.frames_unmatched;  // frames without a match before this one
  t.state = t.observed_state;
  for (int k = 1; k <= gap; ++k) {
    kalman_predict(t.state, noise_);
    kalman_update(t.state, lerp_box(t.detection, box, static_cast<double>(k) / (gap + 1)), noise_);
  }
  kalman_predict(t.state, noise_);
  kalman_update(t.state, box, noise_);
}

// Keeps the observations OC-SORT's direction needs (the last oc_direction_delta + 1 frames) and
// the direction from the one oc_direction_delta frames back to this one.
void Tracker::remember_observation(Track& t, const data::Box& box) const {
  const int delta = config_.oc_direction_delta;
  if (const data::Box* from = previous_observation(t, frame_, delta)) {
    std::array<double, 2> dir{};
    if (centre_direction(*from, box, dir)) t.direction = dir, t.has_direction = true;
  }
  t.observations.emplace_back(frame_, box);
  while (t.observations.size() > 1 && t.observations.front().first < frame_ - delta) t.observations.erase(t.observations.begin());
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
      if (t.frames_unmatched > max_lost_frames_) continue;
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
    t.state = kalman_initiate(d.box, noise_);
    t.hits = 1;
    t.streak = 1;
    t.score = d.score;
    t.score_sum = d.score;
    t.type = d.type;
    t.detection = d.box;
    t.observed_state = t.state;
    t.observations.emplace_back(frame_, d.box);
    // Confirmed at once when one hit suffices, or on the stream's first frame (as ByteTrack:
    // nothing is there yet that a first-frame box could be a duplicate of).
    if (config_.min_hits <= 1 || frame_ == 1) {
      t.status = TrackStatus::kTracked;
      t.id = next_id_++;
    }
    tracks_.push_back(std::move(t));
  }
}

// The report threshold of this frame: the score a match needs (track.report_score, and the
// track.report_quantile of every score seen so far, this frame's included; never above
// track.report_always_score), and the mean score of its earlier matches that exempts a track from
// it (track.report_keep_quantile; infinite: none).
Tracker::ReportThreshold Tracker::report_threshold(const std::vector<data::Detection>& dets) {
  const double none = std::numeric_limits<double>::infinity();
  const double cap = config_.report_always_score > 0 ? config_.report_always_score : none;
  if (!(config_.report_quantile > 0) && !(config_.report_keep_quantile > 0))
    return {std::min(config_.report_score, cap), none};
  for (const auto& d : dets) scores_seen_.add(d.score);
  const double quantile = config_.report_quantile > 0 ? scores_seen_.quantile(config_.report_quantile) : 0;
  const double keep = config_.report_keep_quantile > 0 ? scores_seen_.quantile(config_.report_keep_quantile) : none;
  return {std::min(std::max(config_.report_score, quantile), cap), keep};
}

// Whether the threshold keeps a matched track back this frame.
bool Tracker::below_threshold(const Track& t, const ReportThreshold& threshold) {
  if (!(t.score < threshold.min_score)) return false;
  const int earlier = t.hits - 1;  // the matches before this frame's
  return earlier < 1 || (t.score_sum - t.score) / earlier < threshold.keep_mean;
}

std::vector<TrackedObject> Tracker::report(const ReportThreshold& threshold) {
  std::vector<TrackedObject> out;
  for (const Track& t : tracks_) {
    if (t.status != TrackStatus::kTracked || t.frames_unmatched != 0) continue;
    if (t.found_again && t.streak < config_.refind_hits) continue;
    ++stats_.matched;
    if (below_threshold(t, threshold)) {
      ++stats_.hidden_by_score;
      continue;
    }
    out.push_back({t.id, report_detection_ ? t.detection : state_box(t.state), t.score, t.type});
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.track_id < b.track_id; });
  return out;
}

std::vector<data::MotRow> track_detections(const std::vector<data::Detection>& detections,
                                           const TrackConfig& config) {
  return track_detections(detections, config, {});
}

std::vector<data::MotRow> track_detections(const std::vector<data::Detection>& detections, const TrackConfig& config,
                                           const std::vector<CameraMotion>& motions, TrackStats* stats) {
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
  if (stats != nullptr) *stats = tracker.stats();
  return rows;
}

std::string report_score_warning(const TrackStats& stats, const TrackConfig& config) {
  if (stats.hidden_by_score < 10 || 2 * stats.hidden_by_score < stats.matched) return {};
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "track.report_score=%g / track.report_quantile=%g kept back %ld of the %ld matched boxes (%.0f %%: "
                "their detections scored below the threshold). track.report_score is in the detector's score scale, "
                "track.report_quantile relative to this stream's scores; to report them, lower the one that is set, "
                "e.g. --set track.report_score=0 --set track.report_quantile=0",
                config.report_score, config.report_quantile, stats.hidden_by_score, stats.matched,
                100.0 * static_cast<double>(stats.hidden_by_score) / static_cast<double>(stats.matched));
  return buf;
}

std::vector<data::MotRow> interpolate_gaps(std::vector<data::MotRow> rows, int max_gap) {
  auto by_id_frame = [](const data::MotRow& a, const data::MotRow& b) {
    return a.track_id != b.track_id ? a.track_id < b.track_id : a.frame < b.frame;
  };
  std::sort(rows.begin(), rows.end(), by_id_frame);
  std::vector<data::MotRow> out;
  out.reserve(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    if (i > 0 && rows[i].track_id == rows[i - 1].track_id) {
      const data::MotRow &a = rows[i - 1], &b = rows[i];
      const int gap = b.frame - a.frame - 1;
      for (int k = 1; gap <= max_gap && k <= gap; ++k)
        out.push_back({a.frame + k, a.track_id, lerp_box(a.box, b.box, static_cast<double>(k) / (gap + 1)),
                       std::min(a.conf, b.conf)});
    }
    out.push_back(rows[i]);
  }
  std::stable_sort(out.begin(), out.end(), [](const data::MotRow& a, const data::MotRow& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.track_id < b.track_id;
  });
  return out;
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
