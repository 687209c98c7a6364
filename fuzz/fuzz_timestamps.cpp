// libFuzzer target: KITTI timestamps.txt (`YYYY-MM-DD HH:MM:SS.fffffffff`), data::parse_timestamps.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_timestamps)
