#pragma once
// Internal to src/baselines: checks and state I/O the models share, and the column scaler.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "baselines/features.h"

namespace toi::baselines::detail {

// Throws toi::Error("baselines::<kind>", ...) unless the table has exactly `names` as columns.
void check_columns(const FeatureTable& table, const std::vector<std::string>& names,
                   const std::string& kind);
// check_columns, and at least one row, labels in {0, 1}, both classes present.
void check_trainable(const FeatureTable& table, const std::vector<std::string>& names,
                     const std::string& kind);
// Throws toi::Error("baselines::<kind>", "score before fit (expected fit or load first)").
void check_fitted(bool fitted, const std::string& kind);

// {"kind", "feature_set", "feature_names"}: the head of every saved state.
nlohmann::json state_head(const std::string& kind, const std::string& set,
                          const std::vector<std::string>& names);
// Checks the head of `state` against the model's own, then runs `read` (which may throw
// nlohmann::json errors: they become toi::Error naming the kind).
void read_state(const nlohmann::json& state, const std::string& kind,
                const std::vector<std::string>& names, const std::function<void()>& read);

// Per-column affine map z = (x - offset) * inv_scale, fitted on a training table.
struct Scaler {
  std::vector<double> offset;     // [cols]
  std::vector<double> inv_scale;  // [cols]
  // Standardise: offset = mean, inv_scale = 1 / std (population std; 0 -> 1).
  static Scaler standard(const FeatureTable& table);
  // Min-max to [0, 1]: offset = min, inv_scale = 1 / (max - min) (max = min -> 1).
  static Scaler min_max(const FeatureTable& table);
  // [rows * cols], row-major.
  std::vector<double> apply(const FeatureTable& table) const;
  std::vector<float> apply_float(const FeatureTable& table) const;
  nlohmann::json to_json() const;
  static Scaler from_json(const nlohmann::json& j, size_t cols);
};

double sigmoid(double z);

}  // namespace toi::baselines::detail
