#include "run/state_file.h"

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"

namespace toi::run {

nlohmann::json read_state_file(const std::string& path, const std::string& format, int version,
                               const std::string& noun) {
  if (!file_exists(path)) throw Error(path, 0, "no " + noun + ": train the run first (`toi train --out RUN`)");
  const std::string article = noun.find_first_of("aeiou") == 0 ? "an " : "a ";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, 0, "not " + article + noun + " file (expected JSON): " + e.what());
  }
  if (!j.is_object() || j.value("format", "") != format || j.value("version", 0) != version)
    throw Error(path, 0, "expected a " + format + " file of version " + std::to_string(version));
  return j;
}

}  // namespace toi::run
