// libFuzzer target: a toi checkpoint's container (the zip index with its CRC-32 checks, the
// records, the version), toi::read_zip_index and model::read_checkpoint_header.
#include "checks_checkpoint.h"

TOI_FUZZ_TARGET(toi::fuzz::check_checkpoint)
