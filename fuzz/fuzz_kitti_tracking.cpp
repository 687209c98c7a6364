// libFuzzer target: KITTI tracking label_02 (17 columns), data::parse_kitti_tracking.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_kitti_tracking)
