# core: errors, strict text parsing, atomic file writes, progress bars, a verifying zip index.
# Standard library only.
toi_library(toi_core SOURCES text.cpp fs.cpp progress.cpp zip.cpp DEPS Threads::Threads)
