# tests of src/synth
