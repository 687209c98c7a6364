# tests of src/eval
toi_test(eval SOURCES box_matching_test.cpp metrics_test.cpp report_test.cpp bootstrap_test.cpp per_rule_test.cpp seed_table_test.cpp smoothing_test.cpp
  mot_metrics_test.cpp reasons_test.cpp score_calibration_test.cpp DEPS toi_eval toi_data)
