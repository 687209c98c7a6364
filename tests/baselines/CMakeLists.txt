# tests of src/baselines
toi_test(baselines SOURCES
  features_test.cpp
  heuristics_test.cpp
  logistic_test.cpp
  mlp_test.cpp
  xgboost_test.cpp
  box_model_test.cpp
  cues_test.cpp
  DEPS toi_baselines toi_eval nlohmann_json::nlohmann_json)
