# core: errors, strict text parsing, atomic file writes, progress bars, a verifying zip index,
# the output of a shell command.
# Standard library only. The optimal assignment (Hungarian) of the tracker and the MOT metrics.
toi_library(toi_core SOURCES text.cpp fs.cpp assignment.cpp process.cpp progress.cpp zip.cpp DEPS Threads::Threads)
