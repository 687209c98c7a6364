# tests of src/infer
