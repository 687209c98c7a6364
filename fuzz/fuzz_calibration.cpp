// libFuzzer target: KITTI calib_cam_to_cam.txt, data::parse_kitti_calibration.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_calibration)
