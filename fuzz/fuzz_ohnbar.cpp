// libFuzzer target: Ohn-Bar rankings (`frame obj_id x y w h rank`), data::parse_ohnbar.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_ohnbar)
