# tests of src/train
