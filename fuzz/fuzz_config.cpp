// libFuzzer target: the YAML experiment config, toi::apply_yaml over the defaults.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_config)
