#pragma once
// Hand-built tables and clips shared by the baselines tests.
#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "baselines/features.h"
#include "data/types.h"

namespace toi::baselines::test {

// A table with the columns of `set` and no row.
inline FeatureTable empty_table(const std::string& set = "box",
                                const BaselineConfig& config = BaselineConfig{}) {
  FeatureTable t;
  t.names = feature_names(set, config);
  return t;
}

// Appends a row: the named columns take the given values, every other column 0.
inline void add_row(FeatureTable& t, const std::map<std::string, float>& values, int label) {
  for (const auto& name : t.names) {
    const auto it = values.find(name);
    t.x.push_back(it == values.end() ? 0.f : it->second);
  }
  t.labels.push_back(label);
}

// Deterministic uniform numbers in [0, 1) for toy data (a 64-bit LCG, portable).
class ToyRandom {
 public:
  explicit ToyRandom(uint64_t seed) : state_(seed * 2 + 1) {}
  float next() {
    state_ = state_ * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<float>(static_cast<double>(state_ >> 40) / 16777216.0);
  }

 private:
  uint64_t state_;
};

// `rows` rows whose label is cx > 0.5 (separable), other geometry columns noise.
inline FeatureTable threshold_table(int rows, uint64_t seed) {
  FeatureTable t = empty_table();
  ToyRandom r(seed);
  for (int i = 0; i < rows; ++i) {
    const float cx = r.next();
    add_row(t, {{"cx", cx}, {"cy", r.next()}, {"h", 0.5f * r.next()}, {"age", r.next()}},
            cx > 0.5f ? 1 : 0);
  }
  return t;
}

// `rows` rows whose label is cx + noise > 0.5 (not separable), and the same table as a weighted
// one: every third row of `noisy` weighted 2 against `doubled`, which holds that row twice. A
// weighted fit must equal the fit on the duplicated rows.
struct WeightedPair {
  FeatureTable weighted, doubled;
};
inline WeightedPair weighted_pair(int rows, uint64_t seed) {
  WeightedPair p{empty_table(), empty_table()};
  ToyRandom r(seed);
  for (int i = 0; i < rows; ++i) {
    const float cx = r.next(), cy = r.next();
    const int label = cx + 0.6f * (r.next() - 0.5f) > 0.5f ? 1 : 0;
    const int copies = i % 3 == 0 ? 2 : 1;
    add_row(p.weighted, {{"cx", cx}, {"cy", cy}}, label);
    p.weighted.weights.push_back(static_cast<float>(copies));
    for (int c = 0; c < copies; ++c) add_row(p.doubled, {{"cx", cx}, {"cy", cy}}, label);
  }
  return p;
}

inline data::ClipObject track(int id, std::vector<data::Box> boxes, std::vector<bool> observed,
                              int label = 0) {
  data::ClipObject o;
  o.obj_id = id;
  o.boxes = std::move(boxes);
  o.observed = std::move(observed);
  o.label = label;
  return o;
}

// True when every positive scores above every negative.
inline bool separates(const std::vector<double>& scores, const std::vector<int>& labels) {
  double lowest_positive = 2, highest_negative = -1;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (labels[i] == 1) lowest_positive = std::min(lowest_positive, scores[i]);
    if (labels[i] == 0) highest_negative = std::max(highest_negative, scores[i]);
  }
  return lowest_positive > highest_negative;
}

}  // namespace toi::baselines::test
