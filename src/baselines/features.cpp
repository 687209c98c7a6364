// The "box" feature set, the set dispatch and the table (features.h documents every column).
#include "baselines/features.h"

#include <algorithm>
#include <cmath>

#include "baselines/feature_detail.h"
#include "core/error.h"

namespace toi::baselines {
namespace detail {

RelBox relative(const data::Box& box, FrameSize size) {
  const double w = size.width, h = size.height;
  return RelBox{box.x1 / w, box.y1 / h, box.x2 / w, box.y2 / h};
}

double ego_yaw_feature(const data::Clip& clip) {
  constexpr double kBetaDegS = 2.2;  // the paper's turn threshold beta
  constexpr double kLimit = 5.0;
  return std::clamp(clip.yaw_rate_deg_s / kBetaDegS, -kLimit, kLimit);
}

void check_object(const data::Clip& clip, const data::ClipObject& object) {
  if (object.boxes.empty() || object.boxes.size() != object.observed.size())
    throw Error("baselines::features", 0,
                "clip " + clip.drive_id + ":" + std::to_string(clip.end_frame) + " object " +
                    std::to_string(object.obj_id) + " has " + std::to_string(object.boxes.size()) +
                    " boxes and " + std::to_string(object.observed.size()) +
                    " observed flags (expected T >= 1 of each)");
}

std::vector<std::string> box_feature_names(const BaselineConfig& config) {
  // geometry now
  std::vector<std::string> names = {"cx",     "cy",    "w", "h", "area", "center_offset",
                                    "bottom", "aspect"};
  names.insert(names.end(), {"dcx", "dh", "dbottom", "has_past"});  // motion, window
  names.insert(names.end(), {"dcx_clip", "dh_clip", "dbottom_clip", "has_past_clip"});  // clip
  names.insert(names.end(), {"age"});
  names.insert(names.end(),
               {"log_objects", "rank_height", "rank_bottom", "rank_center", "is_tallest",
                "rank_area", "is_largest", "height_rel", "area_rel", "nearest"});
  names.insert(names.end(), {"ego_yaw"});
  if (config.cue_features) names.insert(names.end(), {"path_ground", "toward_path", "turn_side"});
  return names;
}

}  // namespace detail

namespace {

using detail::RelBox;

// The earliest observed t in [first, last] (first clipped at 0), or -1.
int earliest_observed(const data::ClipObject& object, int first, int last) {
  for (int t = std::max(0, first); t <= last; ++t)
    if (object.observed[t]) return t;
  return -1;
}

// dcx, dh, dbottom, has_past of `now` against the box at `past` (-1: none -> zeros).
void push_motion(const data::ClipObject& object, int past, const RelBox& now, FrameSize size,
                 std::vector<float>& out) {
  if (past < 0) {
    out.insert(out.end(), {0.f, 0.f, 0.f, 0.f});
    return;
  }
  const RelBox p = detail::relative(object.boxes[past], size);
  out.push_back(static_cast<float>(now.cx() - p.cx()));
  out.push_back(static_cast<float>(now.h() - p.h()));
  out.push_back(static_cast<float>(now.bottom() - p.bottom()));
  out.push_back(1.f);
}

void push_geometry(const data::Box& px, const RelBox& b, std::vector<float>& out) {
  const double aspect = px.width() / std::max(px.height(), 1.0f);
  for (double v :
       {b.cx(), b.cy(), b.w(), b.h(), b.w() * b.h(), std::abs(b.cx() - 0.5), b.bottom(), aspect})
    out.push_back(static_cast<float>(v));
}

// The normalised rank of value[i]: (number of j with better(value[j], value[i])) / (n - 1).
template <class Better>
double normalised_rank(const std::vector<double>& value, size_t i, Better better) {
  const size_t n = value.size();
  if (n <= 1) return 0;
  size_t r = 0;
  for (size_t j = 0; j < n; ++j)
    if (better(value[j], value[i])) ++r;
  return static_cast<double>(r) / static_cast<double>(n - 1);
}

// Last-frame heights, bottoms, |cx - 0.5|, areas and centres of every object of the clip: [n].
struct ClipContext {
  std::vector<double> height, bottom, center, area, cx, cy;
};

// Distance to the nearest other box centre (frame-relative units), at most 1; 1 when alone.
double nearest_other(const ClipContext& c, size_t i) {
  double best = 1.0;
  for (size_t j = 0; j < c.cx.size(); ++j)
    if (j != i) best = std::min(best, std::hypot(c.cx[i] - c.cx[j], c.cy[i] - c.cy[j]));
  return best;
}

ClipContext clip_context(const data::Clip& clip, FrameSize size) {
  ClipContext c;
  for (const auto& object : clip.objects) {
    const RelBox b = detail::relative(object.boxes.back(), size);
    c.height.push_back(b.h());
    c.bottom.push_back(b.bottom());
    c.center.push_back(std::abs(b.cx() - 0.5));
    c.area.push_back(b.w() * b.h());
    c.cx.push_back(b.cx());
    c.cy.push_back(b.cy());
  }
  return c;
}

void push_context(const ClipContext& c, size_t i, std::vector<float>& out) {
  const auto larger = [](double a, double b) { return a > b; };
  const auto smaller = [](double a, double b) { return a < b; };
  const double rank_height = normalised_rank(c.height, i, larger);
  out.push_back(static_cast<float>(std::log1p(static_cast<double>(c.height.size()))));
  out.push_back(static_cast<float>(rank_height));
  out.push_back(static_cast<float>(normalised_rank(c.bottom, i, larger)));
  out.push_back(static_cast<float>(normalised_rank(c.center, i, smaller)));
  out.push_back(rank_height == 0 ? 1.f : 0.f);  // no object is taller
  const double rank_area = normalised_rank(c.area, i, larger);
  const double max_h = *std::max_element(c.height.begin(), c.height.end());
  const double max_a = *std::max_element(c.area.begin(), c.area.end());
  out.push_back(static_cast<float>(rank_area));
  out.push_back(rank_area == 0 ? 1.f : 0.f);  // no object is larger
  out.push_back(static_cast<float>(max_h > 0 ? c.height[i] / max_h : 1.0));
  out.push_back(static_cast<float>(max_a > 0 ? c.area[i] / max_a : 1.0));
  out.push_back(static_cast<float>(nearest_other(c, i)));
}

// |cx - 0.5| / (bottom - horizon): the lateral offset from the image's centre line over the depth
// a flat road gives the box's foot, so the same for a static object whatever its distance (in
// camera heights, up to the focal lengths' ratio); at most kMaxGround.
double path_ground(const RelBox& b) {
  constexpr double kMinDepth = 0.02, kMaxGround = 10.0;
  const double below = std::max(b.bottom() - detail::kHorizon, kMinDepth);
  return std::min(std::abs(b.cx() - 0.5) / below, kMaxGround);
}

// path_ground, toward_path, turn_side (features.h) of `now`, with `past` the motion window's box.
void push_cues(const data::Clip& clip, const data::ClipObject& object, int past, const RelBox& now,
               FrameSize size, std::vector<float>& out) {
  const double ground = path_ground(now);
  const double toward = past < 0 ? 0.0 : path_ground(detail::relative(object.boxes[past], size)) - ground;
  out.push_back(static_cast<float>(ground));
  out.push_back(static_cast<float>(toward));
  out.push_back(static_cast<float>(detail::ego_yaw_feature(clip) * 2.0 * (now.cx() - 0.5)));
}

void push_box_row(const data::Clip& clip, size_t i, const ClipContext& context, FrameSize size,
                  const BaselineConfig& config, std::vector<float>& out) {
  const data::ClipObject& object = clip.objects[i];
  const int T = static_cast<int>(object.boxes.size());
  const RelBox now = detail::relative(object.boxes.back(), size);
  const int window_past = earliest_observed(object, T - 1 - config.motion_window, T - 2);
  push_geometry(object.boxes.back(), now, out);
  push_motion(object, window_past, now, size, out);
  push_motion(object, earliest_observed(object, 0, T - 2), now, size, out);
  const auto observed = std::count(object.observed.begin(), object.observed.end(), true);
  out.push_back(static_cast<float>(static_cast<double>(observed) / T));
  push_context(context, i, out);
  out.push_back(static_cast<float>(detail::ego_yaw_feature(clip)));
  if (config.cue_features) push_cues(clip, object, window_past, now, size, out);
}

void check_size(FrameSize size) {
  if (size.width <= 0 || size.height <= 0)
    throw Error("baselines::features", 0,
                "frame size " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                    " (expected positive pixels)");
}

}  // namespace

namespace detail {

void append_box_rows(const data::Clip& clip, FrameSize size, const BaselineConfig& config,
                     std::vector<float>& out) {
  for (const auto& object : clip.objects) check_object(clip, object);
  const ClipContext context = clip_context(clip, size);
  for (size_t i = 0; i < clip.objects.size(); ++i)
    push_box_row(clip, i, context, size, config, out);
}

}  // namespace detail

std::vector<std::string> feature_set_names() { return {"box", "ohnbar"}; }

BaselineConfig box_set_of_width(int columns) {
  BaselineConfig config;
  for (bool cues : {false, true}) {
    config.cue_features = cues;
    if (static_cast<int>(detail::box_feature_names(config).size()) == columns) return config;
  }
  throw Error("baselines::features", 0,
              "the 'box' set has 28 columns, or 31 with baseline.cue_features (got " + std::to_string(columns) + ")");
}

std::vector<std::string> feature_names(const std::string& set, const BaselineConfig& config) {
  if (set == "box") return detail::box_feature_names(config);
  if (set == "ohnbar") return detail::ohnbar_feature_names(config.ohnbar_window);
  throw Error("baselines::features", 0,
              "unknown feature set '" + set + "' (expected box or ohnbar)");
}

void append_clip_features(const data::Clip& clip, FrameSize size, const std::string& set,
                          const BaselineConfig& config, FeatureTable& table) {
  check_size(size);
  const auto names = feature_names(set, config);
  if (table.names.empty() && table.rows() == 0) table.names = names;
  if (table.names != names)
    throw Error("baselines::features", 0,
                "table has " + std::to_string(table.cols()) +
                    " columns of another set (expected the " + std::to_string(names.size()) +
                    " columns of set '" + set + "')");
  if (set == "box")
    detail::append_box_rows(clip, size, config, table.x);
  else
    detail::append_ohnbar_rows(clip, size, config, table.x);
  const bool tracks_weights = table.weights.size() == table.labels.size();
  for (const auto& object : clip.objects) {
    table.labels.push_back(object.label);
    if (tracks_weights) table.weights.push_back(static_cast<float>(clip.weight));
  }
}

bool FeatureTable::weighted() const {
  return std::any_of(weights.begin(), weights.end(), [](float w) { return w != 1.0f; });
}

FeatureTable feature_table(const std::vector<const data::Clip*>& clips,
                           const std::function<FrameSize(const std::string& drive_id)>& size_of,
                           const std::string& set, const BaselineConfig& config) {
  FeatureTable table;
  table.names = feature_names(set, config);
  for (const data::Clip* clip : clips) {
    const FrameSize size = size_of ? size_of(clip->drive_id) : FrameSize{};
    append_clip_features(*clip, size, set, config, table);
  }
  return table;
}

}  // namespace toi::baselines
