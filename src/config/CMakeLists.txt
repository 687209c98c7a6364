# config: the only YAML code; maps every module's config struct to and from YAML and --set.
toi_library(toi_config SOURCES experiment.cpp DEPS toi_core yaml-cpp)
