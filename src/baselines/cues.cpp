#include "baselines/cues.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.h"

namespace toi::baselines {
namespace {

constexpr const char* kWhere = "baselines::cues";

const std::map<std::string, int>& group_of_feature() {
  static const std::map<std::string, int> groups = [] {
    std::map<std::string, int> g;
    for (const char* f : {"w", "h", "area", "cy", "bottom", "aspect", "rank_height", "rank_bottom", "is_tallest",
                          "rank_area", "is_largest", "height_rel", "area_rel"})
      g[f] = 0;
    for (const char* f : {"cx", "center_offset", "rank_center", "path_ground"}) g[f] = 1;
    for (const char* f : {"dh", "dbottom", "dh_clip", "dbottom_clip"}) g[f] = 2;
    for (const char* f : {"dcx", "dcx_clip", "toward_path"}) g[f] = 3;
    g["ego_yaw"] = g["turn_side"] = kTurnCue;
    for (const char* f : {"age", "has_past", "has_past_clip"}) g[f] = 5;
    for (const char* f : {"log_objects", "nearest"}) g[f] = 6;
    return g;
  }();
  return groups;
}

// Shapley weights |S|! (n - |S| - 1)! / n! by coalition size |S|.
std::vector<double> shapley_weights(int n) {
  std::vector<double> factorial(static_cast<size_t>(n) + 1, 1.0);
  for (int i = 1; i <= n; ++i) factorial[static_cast<size_t>(i)] = factorial[static_cast<size_t>(i) - 1] * i;
  std::vector<double> w(static_cast<size_t>(n));
  for (int s = 0; s < n; ++s)
    w[static_cast<size_t>(s)] = factorial[static_cast<size_t>(s)] * factorial[static_cast<size_t>(n - s - 1)] /
                                factorial[static_cast<size_t>(n)];
  return w;
}

// Rows [begin, end) of `rows`, each repeated for every coalition mask (mask bit g set: group g
// keeps the row's value, else the reference's).
FeatureTable coalition_rows(const FeatureTable& rows, int64_t begin, int64_t end, const std::vector<int>& groups,
                            const CueReference& reference, int masks) {
  FeatureTable out;
  out.names = rows.names;
  const int64_t cols = rows.cols();
  out.x.resize(static_cast<size_t>((end - begin) * masks * cols));
  out.labels.assign(static_cast<size_t>((end - begin) * masks), 0);
  float* dst = out.x.data();
  for (int64_t i = begin; i < end; ++i)
    for (int m = 0; m < masks; ++m)
      for (int64_t c = 0; c < cols; ++c)
        *dst++ = (m >> groups[static_cast<size_t>(c)]) & 1 ? rows.row(i)[c]
                                                          : static_cast<float>(reference.means[static_cast<size_t>(c)]);
  return out;
}

}  // namespace

const std::vector<std::string>& cue_names() {
  static const std::vector<std::string> names = {"distance", "path", "closing", "lateral", "turn", "age", "scene"};
  return names;
}

std::vector<int> cues_of_columns(const std::vector<std::string>& feature_names) {
  std::vector<int> out;
  for (const auto& name : feature_names) {
    const auto it = group_of_feature().find(name);
    if (it == group_of_feature().end())
      throw Error(kWhere, 0, "feature '" + name + "' belongs to no cue group (reasons read the 'box' features)");
    out.push_back(it->second);
  }
  return out;
}

double CueAttribution::total() const {
  double sum = bias;
  for (double c : cues) sum += c;
  return sum;
}

std::string top_cue(const CueAttribution& a) {
  int best = -1;
  for (size_t g = 0; g < a.cues.size(); ++g)
    if (a.cues[g] > 0 && (best < 0 || a.cues[g] > a.cues[static_cast<size_t>(best)])) best = static_cast<int>(g);
  return best < 0 ? "" : cue_names()[static_cast<size_t>(best)];
}

double logit(double p) {
  const double q = std::clamp(p, 1e-7, 1.0 - 1e-7);
  return std::log(q / (1.0 - q));
}

CueReference cue_reference(const FeatureTable& table, const std::vector<double>& yaw_rate_deg_s) {
  if (table.rows() == 0) throw Error(kWhere, 0, "a cue reference needs at least one object");
  if (static_cast<int64_t>(yaw_rate_deg_s.size()) != table.rows())
    throw Error(kWhere, 0, std::to_string(yaw_rate_deg_s.size()) + " yaw rates for " +
                               std::to_string(table.rows()) + " rows");
  CueReference r;
  r.feature_names = table.names;
  r.means.assign(static_cast<size_t>(table.cols()), 0.0);
  for (int64_t i = 0; i < table.rows(); ++i)
    for (int64_t c = 0; c < table.cols(); ++c) r.means[static_cast<size_t>(c)] += table.row(i)[c];
  for (double& m : r.means) m /= static_cast<double>(table.rows());
  for (double y : yaw_rate_deg_s) r.yaw_rate_deg_s += y;
  r.yaw_rate_deg_s /= static_cast<double>(table.rows());
  r.objects = table.rows();
  return r;
}

std::vector<CueAttribution> cue_shapley(const FeatureTable& rows, const std::vector<double>& yaw_rate_deg_s,
                                        const CueReference& reference, const RowScorer& score, int64_t chunk) {
  if (reference.feature_names != rows.names)
    throw Error(kWhere, 0, "the cue reference was taken over other features than the rows explained");
  if (static_cast<int64_t>(yaw_rate_deg_s.size()) != rows.rows())
    throw Error(kWhere, 0, "one yaw rate per row expected");
  const std::vector<int> groups = cues_of_columns(rows.names);
  const int n = static_cast<int>(cue_names().size());
  const int masks = 1 << n;
  const std::vector<double> weight = shapley_weights(n);
  std::vector<CueAttribution> out;
  out.reserve(static_cast<size_t>(rows.rows()));
  for (int64_t begin = 0; begin < rows.rows(); begin += std::max<int64_t>(chunk, 1)) {
    const int64_t end = std::min(rows.rows(), begin + std::max<int64_t>(chunk, 1));
    const FeatureTable batch = coalition_rows(rows, begin, end, groups, reference, masks);
    std::vector<double> yaw;
    yaw.reserve(static_cast<size_t>(batch.rows()));
    for (int64_t i = begin; i < end; ++i)
      for (int m = 0; m < masks; ++m)
        yaw.push_back((m >> kTurnCue) & 1 ? yaw_rate_deg_s[static_cast<size_t>(i)] : reference.yaw_rate_deg_s);
    const std::vector<double> scores = score(batch, yaw);
    if (static_cast<int64_t>(scores.size()) != batch.rows())
      throw Error(kWhere, 0, "the scorer returned " + std::to_string(scores.size()) + " scores for " +
                                 std::to_string(batch.rows()) + " rows");
    for (int64_t i = 0; i < end - begin; ++i) {
      std::vector<double> v(static_cast<size_t>(masks));
      for (int m = 0; m < masks; ++m) v[static_cast<size_t>(m)] = logit(scores[static_cast<size_t>(i * masks + m)]);
      CueAttribution a;
      a.bias = v[0];
      a.cues.assign(static_cast<size_t>(n), 0.0);
      for (int m = 0; m < masks; ++m)
        for (int g = 0; g < n; ++g)
          if (!((m >> g) & 1))
            a.cues[static_cast<size_t>(g)] += weight[static_cast<size_t>(__builtin_popcount(static_cast<unsigned>(m)))] *
                                              (v[static_cast<size_t>(m | (1 << g))] - v[static_cast<size_t>(m)]);
      out.push_back(std::move(a));
    }
  }
  return out;
}

std::vector<CueAttribution> grouped_contributions(const std::vector<float>& contributions, int64_t rows,
                                                  const std::vector<std::string>& feature_names) {
  const std::vector<int> groups = cues_of_columns(feature_names);
  const int64_t width = static_cast<int64_t>(feature_names.size()) + 1;
  if (static_cast<int64_t>(contributions.size()) != rows * width)
    throw Error(kWhere, 0, std::to_string(contributions.size()) + " contributions for " + std::to_string(rows) +
                               " rows of " + std::to_string(width) + " (features + bias)");
  std::vector<CueAttribution> out(static_cast<size_t>(rows));
  for (int64_t i = 0; i < rows; ++i) {
    CueAttribution& a = out[static_cast<size_t>(i)];
    a.cues.assign(cue_names().size(), 0.0);
    const float* row = contributions.data() + i * width;
    for (int64_t c = 0; c + 1 < width; ++c) a.cues[static_cast<size_t>(groups[static_cast<size_t>(c)])] += row[c];
    a.bias = row[width - 1];
  }
  return out;
}

}  // namespace toi::baselines
