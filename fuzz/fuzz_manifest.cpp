// libFuzzer target: the prepared-cache manifest (+ a lanes.json), prep::PreparedCache::open and
// prep::check_cache. The input is written as a cache folder under /tmp for each run.
#include <unistd.h>

#include "checks_prep.h"

namespace {
void check_manifest_in_temp(std::string_view input) {
  static const std::string dir =
      (std::filesystem::temp_directory_path() / ("toi-fuzz-manifest-" + std::to_string(::getpid()))).string();
  toi::fuzz::check_manifest(input, dir);
}
}  // namespace

TOI_FUZZ_TARGET(check_manifest_in_temp)
