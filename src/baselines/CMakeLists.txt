# baselines: box-level importance baselines (heuristics, logistic regression, MLP, XGBoost,
# Ohn-Bar's attribute model) on hand features of the boxes. No LibTorch, no OpenCV.
toi_library(toi_baselines SOURCES
  config.cpp
  features.cpp
  ohnbar_features.cpp
  model_util.cpp
  box_model.cpp
  heuristics.cpp
  logistic.cpp
  ohnbar.cpp
  mlp.cpp
  xgboost_model.cpp
  cues.cpp
  DEPS toi_data toi_core nlohmann_json::nlohmann_json toi_xgboost)
