// libFuzzer target: CULane `.lines.txt` (one lane a line, `x y x y ...`), data::parse_culane_lines.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_culane)
