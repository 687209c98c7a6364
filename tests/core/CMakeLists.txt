toi_test(core SOURCES assignment_test.cpp text_test.cpp fs_test.cpp process_test.cpp config_test.cpp DEPS toi_core toi_config)
