#include "baselines/model_util.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace toi::baselines::detail {
namespace {

std::string who(const std::string& kind) { return "baselines::" + kind; }

std::string first_mismatch(const std::vector<std::string>& got,
                           const std::vector<std::string>& expected) {
  for (size_t i = 0; i < expected.size(); ++i)
    if (got[i] != expected[i])
      return "column " + std::to_string(i) + " is '" + got[i] + "' (expected '" + expected[i] +
             "')";
  return "";
}

template <class T>
std::vector<T> apply_as(const Scaler& s, const FeatureTable& table) {
  const int64_t rows = table.rows(), cols = table.cols();
  std::vector<T> z(static_cast<size_t>(rows * cols));
  for (int64_t i = 0; i < rows; ++i) {
    const float* x = table.row(i);
    for (int64_t j = 0; j < cols; ++j)
      z[i * cols + j] = static_cast<T>((x[j] - s.offset[j]) * s.inv_scale[j]);
  }
  return z;
}

std::vector<double> doubles(const nlohmann::json& j, size_t cols, const char* key) {
  auto v = j.at(key).get<std::vector<double>>();
  if (v.size() != cols)
    throw Error("baselines::scaler", 0,
                std::string(key) + " has " + std::to_string(v.size()) + " values (expected " +
                    std::to_string(cols) + ")");
  return v;
}

}  // namespace

void check_columns(const FeatureTable& table, const std::vector<std::string>& names,
                   const std::string& kind) {
  if (table.names.size() != names.size())
    throw Error(who(kind), 0,
                "table has " + std::to_string(table.names.size()) + " columns (expected " +
                    std::to_string(names.size()) + ": " + names.front() + ", ..., " + names.back() +
                    ")");
  if (table.names != names) throw Error(who(kind), 0, first_mismatch(table.names, names));
  if (table.x.size() != static_cast<size_t>(table.rows() * table.cols()))
    throw Error(who(kind), 0,
                "table holds " + std::to_string(table.x.size()) + " values (expected rows " +
                    std::to_string(table.rows()) + " x cols " + std::to_string(table.cols()) + ")");
}

void check_trainable(const FeatureTable& table, const std::vector<std::string>& names,
                     const std::string& kind) {
  check_columns(table, names, kind);
  if (table.rows() == 0)
    throw Error(who(kind), 0, "empty training table (expected at least one row of each class)");
  int64_t positives = 0;
  for (int label : table.labels) {
    if (label != 0 && label != 1)
      throw Error(who(kind), 0, "label " + std::to_string(label) + " (expected 0 or 1)");
    positives += label;
  }
  if (positives == 0 || positives == table.rows())
    throw Error(who(kind), 0,
                "training table has only label " + std::to_string(positives == 0 ? 0 : 1) +
                    " in its " + std::to_string(table.rows()) + " rows (expected both classes)");
}

void check_fitted(bool fitted, const std::string& kind) {
  if (!fitted) throw Error(who(kind), 0, "score before fit (expected fit or load first)");
}

nlohmann::json state_head(const std::string& kind, const std::string& set,
                          const std::vector<std::string>& names) {
  return {{"kind", kind}, {"feature_set", set}, {"feature_names", names}};
}

void read_state(const nlohmann::json& state, const std::string& kind,
                const std::vector<std::string>& names, const std::function<void()>& read) {
  try {
    if (!state.is_object())
      throw Error(who(kind), 0, "state is not a JSON object (expected a saved " + kind + " model)");
    const std::string got = state.at("kind").get<std::string>();
    if (got != kind)
      throw Error(who(kind), 0, "state of kind '" + got + "' (expected '" + kind + "')");
    const auto got_names = state.at("feature_names").get<std::vector<std::string>>();
    if (got_names.size() != names.size())
      throw Error(who(kind), 0,
                  "state has " + std::to_string(got_names.size()) + " feature names (expected " +
                      std::to_string(names.size()) + ")");
    if (got_names != names) throw Error(who(kind), 0, "state " + first_mismatch(got_names, names));
    read();
  } catch (const nlohmann::json::exception& e) {
    throw Error(
        who(kind), 0,
        std::string("malformed state: ") + e.what() + " (expected the JSON written by save())");
  }
}

Scaler Scaler::standard(const FeatureTable& table) {
  const int64_t rows = table.rows(), cols = table.cols();
  Scaler s{std::vector<double>(cols, 0.0), std::vector<double>(cols, 0.0)};
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < cols; ++j) s.offset[j] += table.row(i)[j];
  for (double& m : s.offset) m /= static_cast<double>(std::max<int64_t>(rows, 1));
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < cols; ++j) {
      const double d = table.row(i)[j] - s.offset[j];
      s.inv_scale[j] += d * d;
    }
  for (double& v : s.inv_scale) {
    const double sd = std::sqrt(v / static_cast<double>(std::max<int64_t>(rows, 1)));
    v = sd > 0 ? 1.0 / sd : 1.0;
  }
  return s;
}

Scaler Scaler::min_max(const FeatureTable& table) {
  const int64_t rows = table.rows(), cols = table.cols();
  std::vector<double> lo(cols, HUGE_VAL), hi(cols, -HUGE_VAL);
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < cols; ++j) {
      lo[j] = std::min(lo[j], static_cast<double>(table.row(i)[j]));
      hi[j] = std::max(hi[j], static_cast<double>(table.row(i)[j]));
    }
  Scaler s{lo, std::vector<double>(cols, 1.0)};
  for (int64_t j = 0; j < cols; ++j) {
    if (rows == 0) s.offset[j] = 0;
    if (rows > 0 && hi[j] > lo[j]) s.inv_scale[j] = 1.0 / (hi[j] - lo[j]);
  }
  return s;
}

std::vector<double> Scaler::apply(const FeatureTable& table) const {
  return apply_as<double>(*this, table);
}

std::vector<float> Scaler::apply_float(const FeatureTable& table) const {
  return apply_as<float>(*this, table);
}

nlohmann::json Scaler::to_json() const { return {{"offset", offset}, {"inv_scale", inv_scale}}; }

Scaler Scaler::from_json(const nlohmann::json& j, size_t cols) {
  return Scaler{doubles(j, cols, "offset"), doubles(j, cols, "inv_scale")};
}

double sigmoid(double z) {
  return z >= 0 ? 1.0 / (1.0 + std::exp(-z)) : std::exp(z) / (1.0 + std::exp(z));
}

}  // namespace toi::baselines::detail
