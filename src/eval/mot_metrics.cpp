#include "eval/mot_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_map>

#include "core/assignment.h"
#include "core/box_iou.h"
#include "core/error.h"

namespace toi::eval {
namespace {

// ---- the boxes of a sequence, frame by frame -----------------------------------------------

// Each scored frame's boxes, sorted by id.
class FrameIndex {
 public:
  FrameIndex(const std::vector<MotBox>& boxes, int last_frame, const std::string& origin);
  const std::vector<MotBox>& at(int frame) const { return frames_[frame]; }
  // The box of `id` in `frame`, or nullptr (also for a frame outside the scored range).
  const MotBox* find(int frame, int id) const;

 private:
  std::vector<std::vector<MotBox>> frames_;
};

void check_box(const MotBox& b, const std::string& origin) {
  const std::string where = "id " + std::to_string(b.id) + " in frame " + std::to_string(b.frame);
  if (b.frame < 0) throw Error(origin, 0, "negative frame (" + where + ")");
  if (!std::isfinite(b.left) || !std::isfinite(b.top) || !std::isfinite(b.width) ||
      !std::isfinite(b.height))
    throw Error(origin, 0, "expected finite box coordinates (" + where + ")");
  if (b.width < 0 || b.height < 0)
    throw Error(origin, 0, "expected width and height >= 0 (" + where + ")");
}

FrameIndex::FrameIndex(const std::vector<MotBox>& boxes, int last_frame, const std::string& origin)
    : frames_(static_cast<size_t>(last_frame + 1)) {
  for (const MotBox& b : boxes) {
    check_box(b, origin);
    if (b.frame <= last_frame) frames_[b.frame].push_back(b);  // later frames are not scored
  }
  for (auto& frame : frames_) {
    std::sort(frame.begin(), frame.end(),
              [](const MotBox& a, const MotBox& b) { return a.id < b.id; });
    for (size_t i = 1; i < frame.size(); ++i)
      if (frame[i].id == frame[i - 1].id)
        throw Error(origin, 0,
                    "id " + std::to_string(frame[i].id) + " has two boxes in frame " +
                        std::to_string(frame[i].frame) +
                        " (0-based; expected one box per id and frame)");
  }
}

const MotBox* FrameIndex::find(int frame, int id) const {
  if (frame < 0 || frame >= static_cast<int>(frames_.size())) return nullptr;
  const auto& boxes = frames_[frame];
  auto it = std::lower_bound(boxes.begin(), boxes.end(), id,
                             [](const MotBox& b, int value) { return b.id < value; });
  return it != boxes.end() && it->id == id ? &*it : nullptr;
}

// The last scored frame: the last ground-truth frame (the devkit drops the result's later
// frames); without ground truth the last track frame. -1 when there is no box at all.
int last_scored_frame(const std::vector<MotBox>& gt, const std::vector<MotBox>& tracks) {
  int last = -1;
  for (const MotBox& b : gt.empty() ? tracks : gt) last = std::max(last, b.frame);
  return last;
}

bool is_match(double iou, const MotOptions& options) {
  return 1.0 - iou <= 1.0 - options.min_iou;  // the devkit tests the distance 1 - IoU
}

bool has_gt(const std::vector<MotMatch>& matches, int gt_id) {
  return std::any_of(matches.begin(), matches.end(),
                     [&](const MotMatch& m) { return m.gt_id == gt_id; });
}
bool has_track(const std::vector<MotMatch>& matches, int track_id) {
  return std::any_of(matches.begin(), matches.end(),
                     [&](const MotMatch& m) { return m.track_id == track_id; });
}

// ---- the steps of one frame ------------------------------------------------------------------

// a. The previous frame's correspondences whose IoU is still >= min_iou.
std::vector<MotMatch> keep_previous_matches(const std::vector<MotMatch>& previous, int frame,
                                            const FrameIndex& gt, const FrameIndex& tracks,
                                            const MotOptions& options) {
  std::vector<MotMatch> kept;
  for (const MotMatch& p : previous) {
    const MotBox* g = gt.find(frame, p.gt_id);
    const MotBox* h = tracks.find(frame, p.track_id);
    if (!g || !h) continue;
    const double iou = box_iou(*g, *h);
    if (is_match(iou, options)) kept.push_back(MotMatch{p.gt_id, p.track_id, iou, false});
  }
  return kept;
}

// b. The optimal assignment of the objects and track boxes left: most pairs, then least total
// distance 1 - IoU, among pairs with IoU >= min_iou.
void add_optimal_matches(const std::vector<MotBox>& gt_now, const std::vector<MotBox>& tracks_now,
                         const MotOptions& options, std::vector<MotMatch>& matches) {
  std::vector<const MotBox*> free_gt, free_tracks;
  for (const MotBox& g : gt_now)
    if (!has_gt(matches, g.id)) free_gt.push_back(&g);
  for (const MotBox& h : tracks_now)
    if (!has_track(matches, h.id)) free_tracks.push_back(&h);
  const int rows = static_cast<int>(free_gt.size()), cols = static_cast<int>(free_tracks.size());
  std::vector<double> distance(static_cast<size_t>(rows) * cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      distance[static_cast<size_t>(r) * cols + c] = 1.0 - box_iou(*free_gt[r], *free_tracks[c]);
  for (const auto& [r, c] : max_matching_min_cost(distance, rows, cols, 1.0 - options.min_iou))
    matches.push_back(MotMatch{free_gt[r]->id, free_tracks[c]->id,
                               1.0 - distance[static_cast<size_t>(r) * cols + c], false});
  std::sort(matches.begin(), matches.end(),
            [](const MotMatch& a, const MotMatch& b) { return a.gt_id < b.gt_id; });
}

// c. ID switches: matched to another track than at its last match, and annotated in the
// previous frame (clearMOTMex's condition). Updates each object's last track.
void mark_id_switches(int frame, const FrameIndex& gt, std::vector<MotMatch>& matches,
                      std::unordered_map<int, int>& last_track_of) {
  for (MotMatch& m : matches) {
    auto it = last_track_of.find(m.gt_id);
    m.id_switch = it != last_track_of.end() && it->second != m.track_id &&
                  gt.find(frame - 1, m.gt_id) != nullptr;
    last_track_of[m.gt_id] = m.track_id;
  }
}

// The frame's events: its matches, the objects left (misses), the track boxes left (FP).
MotFrame frame_events(int frame, const std::vector<MotBox>& gt_now,
                      const std::vector<MotBox>& tracks_now, std::vector<MotMatch> matches) {
  MotFrame out;
  out.frame = frame;
  for (const MotBox& g : gt_now)
    if (!has_gt(matches, g.id)) out.misses.push_back(g.id);
  for (const MotBox& h : tracks_now)
    if (!has_track(matches, h.id)) out.false_positives.push_back(h.id);
  out.matches = std::move(matches);
  return out;
}

// ---- identity matching -------------------------------------------------------------------

// Dense indexes 0..n-1 of the ids of a set of boxes, and each id's number of boxes.
struct Trajectories {
  std::unordered_map<int, int> index_of_id;
  std::vector<int64_t> length;
  explicit Trajectories(const FrameIndex& index, int frames) {
    for (int t = 0; t < frames; ++t)
      for (const MotBox& b : index.at(t)) {
        auto [it, added] = index_of_id.emplace(b.id, static_cast<int>(length.size()));
        if (added) length.push_back(0);
        ++length[it->second];
      }
  }
  int size() const { return static_cast<int>(length.size()); }
  int64_t boxes() const {
    int64_t n = 0;
    for (int64_t l : length) n += l;
    return n;
  }
};

// overlap[g * tracks + h]: frames where object g and track h overlap with IoU >= min_iou.
std::vector<int64_t> overlapping_frames(const FrameIndex& gt, const FrameIndex& tracks, int frames,
                                        const Trajectories& gt_traj, const Trajectories& track_traj,
                                        const MotOptions& options) {
  std::vector<int64_t> overlap(static_cast<size_t>(gt_traj.size()) * track_traj.size(), 0);
  for (int t = 0; t < frames; ++t)
    for (const MotBox& g : gt.at(t))
      for (const MotBox& h : tracks.at(t))
        if (is_match(box_iou(g, h), options))
          ++overlap[static_cast<size_t>(gt_traj.index_of_id.at(g.id)) * track_traj.size() +
                    track_traj.index_of_id.at(h.id)];
  return overlap;
}

// The part of the identity matching that matters: the trajectories that overlap some partner
// in at least one frame. Any other one ends on its dummy partner (pairing it costs its boxes
// plus the partner's, as the two dummies do), so leaving it out keeps the optimum and keeps the
// assignment small on long sequences with many short tracks.
struct IdentityProblem {
  std::vector<int64_t> gt_length, track_length;  // boxes of each kept trajectory
  std::vector<int64_t> overlap;                  // [kept objects x kept tracks]
};

IdentityProblem overlapping_part(const std::vector<int64_t>& overlap, const Trajectories& gt_traj,
                                 const Trajectories& track_traj) {
  const int ng = gt_traj.size(), nt = track_traj.size();
  std::vector<int> kept_gt, kept_tracks;
  std::vector<char> track_overlaps(static_cast<size_t>(nt), 0);
  for (int g = 0; g < ng; ++g) {
    bool any = false;
    for (int h = 0; h < nt; ++h)
      if (overlap[static_cast<size_t>(g) * nt + h] > 0) any = true, track_overlaps[h] = 1;
    if (any) kept_gt.push_back(g);
  }
  for (int h = 0; h < nt; ++h)
    if (track_overlaps[h]) kept_tracks.push_back(h);
  IdentityProblem p;
  for (int g : kept_gt) p.gt_length.push_back(gt_traj.length[g]);
  for (int h : kept_tracks) p.track_length.push_back(track_traj.length[h]);
  for (int g : kept_gt)
    for (int h : kept_tracks) p.overlap.push_back(overlap[static_cast<size_t>(g) * nt + h]);
  return p;
}

// The bipartite cost matrix of Ristani et al.: rows are the objects then one dummy per track,
// columns the tracks then one dummy per object.
//   object g - track h:          unmatched boxes of both, (len g - overlap) + (len h - overlap)
//   object g - its own dummy:    len g (all its boxes are missed)
//   track h's dummy - track h:   len h (all its boxes are false positives)
//   dummy - dummy:               0
//   any other pair with a dummy: forbidden (a cost above the all-dummies assignment)
std::vector<double> identity_cost(const IdentityProblem& p) {
  const int ng = static_cast<int>(p.gt_length.size()), nt = static_cast<int>(p.track_length.size());
  const int n = ng + nt;
  double forbidden = 1;
  for (int64_t l : p.gt_length) forbidden += static_cast<double>(l);
  for (int64_t l : p.track_length) forbidden += static_cast<double>(l);
  std::vector<double> cost(static_cast<size_t>(n) * n, 0.0);
  auto at = [&](int r, int c) -> double& { return cost[static_cast<size_t>(r) * n + c]; };
  for (int g = 0; g < ng; ++g)
    for (int h = 0; h < nt; ++h) {
      const int64_t tp = p.overlap[static_cast<size_t>(g) * nt + h];
      at(g, h) = static_cast<double>(p.gt_length[g] - tp + p.track_length[h] - tp);
    }
  for (int g = 0; g < ng; ++g)
    for (int d = 0; d < ng; ++d) at(g, nt + d) = d == g ? p.gt_length[g] : forbidden;
  for (int d = 0; d < nt; ++d)
    for (int h = 0; h < nt; ++h) at(ng + d, h) = d == h ? p.track_length[h] : forbidden;
  return cost;
}

// IDTP of the minimum-cost assignment: the overlaps of the object-track pairs it makes.
int64_t optimal_idtp(const IdentityProblem& p) {
  const int ng = static_cast<int>(p.gt_length.size()), nt = static_cast<int>(p.track_length.size());
  const auto assignment = min_cost_assignment(identity_cost(p), ng + nt, ng + nt);
  int64_t idtp = 0;
  for (int g = 0; g < ng; ++g)
    if (assignment[g] < nt) idtp += p.overlap[static_cast<size_t>(g) * nt + assignment[g]];
  return idtp;
}

double percent(double numerator, double denominator) {
  return denominator > 0 ? 100.0 * numerator / denominator : 0.0;
}

}  // namespace

double box_iou(const MotBox& a, const MotBox& b) {
  return box_iou_xyxy(a.left, a.top, a.left + a.width, a.top + a.height, b.left, b.top, b.left + b.width,
                      b.top + b.height);
}

std::vector<MotFrame> match_frames(const std::vector<MotBox>& gt, const std::vector<MotBox>& tracks,
                                   const MotOptions& options) {
  const int last = last_scored_frame(gt, tracks);
  const FrameIndex gt_index(gt, last, options.gt_origin);
  const FrameIndex track_index(tracks, last, options.tracks_origin);
  std::vector<MotFrame> frames;
  std::unordered_map<int, int> last_track_of;  // object id -> track id of its last match
  std::vector<MotMatch> previous;
  for (int t = 0; t <= last; ++t) {
    std::vector<MotMatch> matches =
        keep_previous_matches(previous, t, gt_index, track_index, options);
    add_optimal_matches(gt_index.at(t), track_index.at(t), options, matches);
    mark_id_switches(t, gt_index, matches, last_track_of);
    frames.push_back(frame_events(t, gt_index.at(t), track_index.at(t), std::move(matches)));
    previous = frames.back().matches;
  }
  return frames;
}

EventCounts count_events(const std::vector<MotFrame>& frames) {
  EventCounts c;
  c.frames = static_cast<int64_t>(frames.size());
  for (const MotFrame& f : frames) {
    c.matches += static_cast<int64_t>(f.matches.size());
    c.misses += static_cast<int64_t>(f.misses.size());
    c.false_positives += static_cast<int64_t>(f.false_positives.size());
    for (const MotMatch& m : f.matches) {
      c.iou_sum += m.iou;
      c.id_switches += m.id_switch ? 1 : 0;
    }
  }
  c.gt_boxes = c.matches + c.misses;
  c.track_boxes = c.matches + c.false_positives;
  return c;
}

Coverage trajectory_coverage(const std::vector<MotFrame>& frames) {
  struct Frames {
    int64_t annotated = 0, tracked = 0;
  };
  std::map<int, Frames> per_object;
  for (const MotFrame& f : frames) {
    for (const MotMatch& m : f.matches) {
      Frames& n = per_object[m.gt_id];
      ++n.annotated;
      ++n.tracked;
    }
    for (int id : f.misses) ++per_object[id].annotated;
  }
  Coverage c;
  for (const auto& [id, n] : per_object) {
    ++c.gt_trajectories;
    // Integer tests of tracked / annotated < 0.2 and <= 0.8 (the devkit's comparisons).
    const bool lost = 5 * n.tracked < n.annotated, partial = 5 * n.tracked <= 4 * n.annotated;
    ++(lost ? c.mostly_lost : partial ? c.partially_tracked : c.mostly_tracked);
  }
  return c;
}

int64_t count_fragmentations(const std::vector<MotFrame>& frames) {
  // Every gap between two consecutive tracked frames of an object is one change from tracked to
  // untracked inside its tracked span.
  std::unordered_map<int, int> last_tracked_frame;
  int64_t fragmentations = 0;
  for (const MotFrame& f : frames)
    for (const MotMatch& m : f.matches) {
      auto [it, first] = last_tracked_frame.emplace(m.gt_id, f.frame);
      if (!first && f.frame - it->second > 1) ++fragmentations;
      it->second = f.frame;
    }
  return fragmentations;
}

IdentityCounts identity_counts(const std::vector<MotBox>& gt, const std::vector<MotBox>& tracks,
                               const MotOptions& options) {
  const int last = last_scored_frame(gt, tracks);
  const FrameIndex gt_index(gt, last, options.gt_origin);
  const FrameIndex track_index(tracks, last, options.tracks_origin);
  const Trajectories gt_traj(gt_index, last + 1), track_traj(track_index, last + 1);
  const auto overlap =
      overlapping_frames(gt_index, track_index, last + 1, gt_traj, track_traj, options);
  IdentityCounts c;
  c.idtp = optimal_idtp(overlapping_part(overlap, gt_traj, track_traj));
  c.idfn = gt_traj.boxes() - c.idtp;
  c.idfp = track_traj.boxes() - c.idtp;
  return c;
}

MotCounts& MotCounts::operator+=(const MotCounts& o) {
  events.frames += o.events.frames;
  events.gt_boxes += o.events.gt_boxes;
  events.track_boxes += o.events.track_boxes;
  events.matches += o.events.matches;
  events.false_positives += o.events.false_positives;
  events.misses += o.events.misses;
  events.id_switches += o.events.id_switches;
  events.iou_sum += o.events.iou_sum;
  coverage.gt_trajectories += o.coverage.gt_trajectories;
  coverage.mostly_tracked += o.coverage.mostly_tracked;
  coverage.partially_tracked += o.coverage.partially_tracked;
  coverage.mostly_lost += o.coverage.mostly_lost;
  fragmentations += o.fragmentations;
  identity.idtp += o.identity.idtp;
  identity.idfp += o.identity.idfp;
  identity.idfn += o.identity.idfn;
  return *this;
}

MotMetrics mot_metrics_of(const std::string& name, const MotCounts& counts) {
  const EventCounts& e = counts.events;
  const IdentityCounts& id = counts.identity;
  MotMetrics m;
  m.name = name;
  m.counts = counts;
  m.idf1 = percent(2.0 * id.idtp, 2.0 * id.idtp + id.idfp + id.idfn);
  m.idp = percent(id.idtp, id.idtp + id.idfp);
  m.idr = percent(id.idtp, id.idtp + id.idfn);
  m.recall = percent(e.matches, e.gt_boxes);
  m.precision = percent(e.matches, e.matches + e.false_positives);
  m.far = e.frames > 0 ? static_cast<double>(e.false_positives) / e.frames : 0.0;
  m.mota = e.gt_boxes > 0
               ? 100.0 - percent(e.misses + e.false_positives + e.id_switches, e.gt_boxes)
               : 0.0;
  m.motp = percent(e.iou_sum, e.matches);
  return m;
}

MotMetrics evaluate_mot_sequence(const std::string& name, const std::vector<MotBox>& gt,
                                 const std::vector<MotBox>& tracks, const MotOptions& options) {
  const std::vector<MotFrame> frames = match_frames(gt, tracks, options);
  MotCounts counts;
  counts.events = count_events(frames);
  counts.coverage = trajectory_coverage(frames);
  counts.fragmentations = count_fragmentations(frames);
  counts.identity = identity_counts(gt, tracks, options);
  return mot_metrics_of(name, counts);
}

MotMetrics overall_mot_metrics(const std::vector<MotMetrics>& sequences) {
  MotCounts sum;
  for (const MotMetrics& s : sequences) sum += s.counts;
  return mot_metrics_of("OVERALL", sum);
}

std::string mot_table(const std::vector<MotMetrics>& sequences) {
  std::vector<MotMetrics> rows = sequences;
  rows.push_back(overall_mot_metrics(sequences));
  int name_width = 8;
  for (const MotMetrics& r : rows)
    name_width = std::max(name_width, static_cast<int>(r.name.size()));
  char line[512];
  std::snprintf(line, sizeof line,
                "%-*s %6s %6s %6s %6s %6s %5s %5s %5s %5s %7s %7s %5s %5s %6s %6s\n", name_width,
                "sequence", "IDF1", "IDP", "IDR", "Rcll", "Prcn", "GT", "MT", "PT", "ML", "FP",
                "FN", "IDs", "FM", "MOTA", "MOTP");
  std::string out = line;
  for (const MotMetrics& r : rows) {
    const MotCounts& c = r.counts;
    std::snprintf(line, sizeof line,
                  "%-*s %6.1f %6.1f %6.1f %6.1f %6.1f %5lld %5lld %5lld %5lld %7lld %7lld %5lld "
                  "%5lld %6.1f %6.1f\n",
                  name_width, r.name.c_str(), r.idf1, r.idp, r.idr, r.recall, r.precision,
                  static_cast<long long>(c.coverage.gt_trajectories),
                  static_cast<long long>(c.coverage.mostly_tracked),
                  static_cast<long long>(c.coverage.partially_tracked),
                  static_cast<long long>(c.coverage.mostly_lost),
                  static_cast<long long>(c.events.false_positives),
                  static_cast<long long>(c.events.misses),
                  static_cast<long long>(c.events.id_switches),
                  static_cast<long long>(c.fragmentations), r.mota, r.motp);
    out += line;
  }
  return out;
}

}  // namespace toi::eval
