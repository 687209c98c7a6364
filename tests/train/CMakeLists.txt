# tests of src/train
toi_test(train SOURCES loss_test.cpp DEPS toi_train TORCH)
