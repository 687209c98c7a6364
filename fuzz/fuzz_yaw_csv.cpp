// libFuzzer target: per-frame yaw rates, data::parse_yaw_csv.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_yaw_csv)
