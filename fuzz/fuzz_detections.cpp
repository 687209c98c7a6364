// libFuzzer target: detections without ids (MOT det.txt, KITTI + score), data::parse_detections.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_detections)
