# tests of src/eval
