// libFuzzer target: TOI annotations (`frame obj_id x1 y1 x2 y2 label`), data::parse_toi.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_toi)
