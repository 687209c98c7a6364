# tests of src/synth: the label rules on constructed scenes (pure), and generated sets read back by
# the data layer's parsers (and prep's flow / label map readers), the simulated detector.
toi_test(synth SOURCES labels_test.cpp synth_test.cpp detections_test.cpp DEPS toi_synth toi_data toi_prep)
