# tests of src/run
toi_test(run SOURCES batch_builder_test.cpp state_file_test.cpp DEPS toi_run TORCH)
