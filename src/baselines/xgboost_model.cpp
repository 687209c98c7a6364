// The XGBoost baseline (xgboost_model.h): XGBoost's C API behind RAII handles.
#include "baselines/xgboost_model.h"

#include <xgboost/c_api.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include "baselines/model_util.h"
#include "core/error.h"

namespace toi::baselines {
namespace {

const char* const kSaveConfig = R"({"format": "json"})";
const char* const kPredictConfig =
    R"({"type": 0, "training": false, "iteration_begin": 0, "iteration_end": 0, "strict_shape": false})";
// type 2: per-feature contributions (TreeSHAP), the bias in the last column.
const char* const kContribsConfig =
    R"({"type": 2, "training": false, "iteration_begin": 0, "iteration_end": 0, "strict_shape": false})";

void check(int rc, const char* call) {
  if (rc != 0)
    throw Error("baselines::xgboost", 0, std::string(call) + " failed: " + XGBGetLastError());
}

struct DMatrixFree {
  void operator()(void* m) const { XGDMatrixFree(m); }
};
using DMatrix = std::unique_ptr<void, DMatrixFree>;

// The table's rows as a dense DMatrix (no value is missing), with its labels (and sample
// weights, where some differ from 1).
DMatrix make_dmatrix(const FeatureTable& table) {
  DMatrixHandle handle = nullptr;
  check(XGDMatrixCreateFromMat(table.x.data(), static_cast<bst_ulong>(table.rows()),
                               static_cast<bst_ulong>(table.cols()),
                               std::numeric_limits<float>::quiet_NaN(), &handle),
        "XGDMatrixCreateFromMat");
  DMatrix m(handle);
  const std::vector<float> labels(table.labels.begin(), table.labels.end());
  check(
      XGDMatrixSetFloatInfo(handle, "label", labels.data(), static_cast<bst_ulong>(labels.size())),
      "XGDMatrixSetFloatInfo(label)");
  if (table.weighted())
    check(XGDMatrixSetFloatInfo(handle, "weight", table.weights.data(), static_cast<bst_ulong>(table.weights.size())),
          "XGDMatrixSetFloatInfo(weight)");
  return m;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// baseline.xgb_monotone: +1 where a taller, larger, lower-on-screen (nearer) box is never less
// important, -1 for the ranks (0 = tallest / largest / lowest / most central) and the distance
// from the centre; 0 elsewhere.
std::string monotone_constraints(const std::vector<std::string>& names) {
  static const std::vector<std::pair<std::string, int>> kSigns = {
      {"h", 1},           {"area", 1},       {"bottom", 1},      {"height_rel", 1}, {"area_rel", 1},
      {"is_tallest", 1},  {"is_largest", 1}, {"center_offset", -1}, {"rank_height", -1},
      {"rank_bottom", -1}, {"rank_center", -1}, {"rank_area", -1}};
  std::string out = "(";
  for (size_t i = 0; i < names.size(); ++i) {
    int sign = 0;
    for (const auto& [name, s] : kSigns)
      if (name == names[i]) sign = s;
    out += (i ? "," : "") + std::to_string(sign);
  }
  return out + ")";
}

std::vector<std::pair<std::string, std::string>> train_params(const BaselineConfig& c,
                                                              const std::vector<std::string>& names) {
  std::vector<std::pair<std::string, std::string>> p = {
      {"objective", "binary:logistic"},           {"tree_method", "hist"},
      {"max_depth", std::to_string(c.xgb_depth)}, {"eta", number(c.xgb_eta)},
      {"subsample", number(c.xgb_subsample)},     {"seed", std::to_string(c.seed)},
      {"nthread", std::to_string(c.threads)},     {"verbosity", "0"}};
  if (c.xgb_min_child_weight != 1.0) p.emplace_back("min_child_weight", number(c.xgb_min_child_weight));
  if (c.xgb_colsample != 1.0) p.emplace_back("colsample_bytree", number(c.xgb_colsample));
  if (c.xgb_monotone) p.emplace_back("monotone_constraints", monotone_constraints(names));
  return p;
}

void set_param(BoosterHandle booster, const std::string& name, const std::string& value) {
  check(XGBoosterSetParam(booster, name.c_str(), value.c_str()),
        ("XGBoosterSetParam(" + name + ")").c_str());
}

}  // namespace

void XgboostModel::BoosterFree::operator()(void* booster) const { XGBoosterFree(booster); }

XgboostModel::XgboostModel(const BaselineConfig& config)
    : config_(config), names_(feature_names("box", config)) {}

void XgboostModel::fit(const FeatureTable& train) {
  detail::check_trainable(train, names_, kind());
  const DMatrix dtrain = make_dmatrix(train);
  DMatrixHandle dmats[] = {dtrain.get()};
  BoosterHandle handle = nullptr;
  check(XGBoosterCreate(dmats, 1, &handle), "XGBoosterCreate");
  std::unique_ptr<void, BoosterFree> booster(handle);
  for (const auto& [name, value] : train_params(config_, names_)) set_param(handle, name, value);
  for (int iter = 0; iter < config_.xgb_trees; ++iter)
    check(XGBoosterUpdateOneIter(handle, iter, dtrain.get()), "XGBoosterUpdateOneIter");
  booster_ = std::move(booster);
}

std::vector<double> XgboostModel::score(const FeatureTable& x) const {
  const std::vector<float> p = predict(x, kPredictConfig, 0, "prediction");
  return std::vector<double>(p.begin(), p.end());
}

std::vector<float> XgboostModel::margin_contributions(const FeatureTable& x) const {
  return predict(x, kContribsConfig, static_cast<int64_t>(names_.size() + 1), "contributions");
}

std::vector<float> XgboostModel::predict(const FeatureTable& x, const char* predict_config, int64_t width,
                                         const char* what) const {
  detail::check_fitted(booster_ != nullptr, kind());
  detail::check_columns(x, names_, kind());
  if (x.rows() == 0) return {};
  const DMatrix dmat = make_dmatrix(x);
  const bst_ulong* shape = nullptr;
  bst_ulong dim = 0;
  const float* out = nullptr;
  check(XGBoosterPredictFromDMatrix(booster_.get(), dmat.get(), predict_config, &shape, &dim, &out),
        "XGBoosterPredictFromDMatrix");
  const bool ok = width == 0 ? dim == 1 && shape[0] == static_cast<bst_ulong>(x.rows())
                             : dim == 2 && shape[0] == static_cast<bst_ulong>(x.rows()) &&
                                   shape[1] == static_cast<bst_ulong>(width);
  if (!ok)
    throw Error("baselines::xgboost", 0,
                std::string(what) + " of shape " + std::to_string(dim) + "-d (expected [" + std::to_string(x.rows()) +
                    (width == 0 ? "" : ", " + std::to_string(width)) + "])");
  return std::vector<float>(out, out + x.rows() * std::max<int64_t>(width, 1));
}

nlohmann::json XgboostModel::save() const {
  detail::check_fitted(booster_ != nullptr, kind());
  bst_ulong len = 0;
  const char* buf = nullptr;
  check(XGBoosterSaveModelToBuffer(booster_.get(), kSaveConfig, &len, &buf),
        "XGBoosterSaveModelToBuffer");
  nlohmann::json state = detail::state_head(kind(), feature_set(), names_);
  nlohmann::json params;
  for (const auto& [name, value] : train_params(config_, names_)) params[name] = value;
  params["num_boost_round"] = config_.xgb_trees;
  state["params"] = params;
  state["model_json"] = std::string(buf, len);
  return state;
}

void XgboostModel::load(const nlohmann::json& state) {
  detail::read_state(state, kind(), names_, [&] {
    const std::string model = state.at("model_json").get<std::string>();
    BoosterHandle handle = nullptr;
    check(XGBoosterCreate(nullptr, 0, &handle), "XGBoosterCreate");
    std::unique_ptr<void, BoosterFree> booster(handle);
    check(XGBoosterLoadModelFromBuffer(handle, model.data(), static_cast<bst_ulong>(model.size())),
          "XGBoosterLoadModelFromBuffer");
    bst_ulong features = 0;
    check(XGBoosterGetNumFeature(handle, &features), "XGBoosterGetNumFeature");
    if (features != names_.size())
      throw Error("baselines::xgboost", 0,
                  "model reads " + std::to_string(features) + " features (expected " +
                      std::to_string(names_.size()) + ")");
    set_param(handle, "nthread", std::to_string(config_.threads));
    booster_ = std::move(booster);
  });
}

}  // namespace toi::baselines
