// libFuzzer target: MOTChallenge boxes, data::parse_mot.
#include "checks.h"

TOI_FUZZ_TARGET(toi::fuzz::check_mot)
