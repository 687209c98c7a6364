# tests of src/track (the real-data test scores the tracker with eval's MOTChallenge metrics)
toi_test(track SOURCES kalman_test.cpp camera_motion_test.cpp seqinfo_test.cpp tracker_test.cpp tracker_realdata_test.cpp
         DEPS toi_track toi_eval toi_data toi_core)
