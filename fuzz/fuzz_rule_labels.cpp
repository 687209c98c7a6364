// libFuzzer target: the synthetic world's rule side file, data::parse_rule_labels.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_rule_labels)
