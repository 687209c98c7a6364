// libFuzzer target: one KITTI raw OXTS file (one line of 30 numbers), data::parse_oxts.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_oxts)
