# track: the online multi-object tracker (ByteTrack association over a constant-velocity Kalman
# filter per track). Standard library, core (assignment) and data (box types) only.
toi_library(toi_track SOURCES kalman.cpp camera_motion.cpp tracker.cpp seqinfo.cpp DEPS toi_data toi_core)
