# tests of src/eval
toi_test(eval SOURCES metrics_test.cpp report_test.cpp bootstrap_test.cpp per_rule_test.cpp seed_table_test.cpp DEPS toi_eval)
