# core: errors, strict text parsing, atomic file writes, progress bars. Standard library only.
toi_library(toi_core SOURCES text.cpp fs.cpp progress.cpp DEPS Threads::Threads)
