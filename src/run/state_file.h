#pragma once
// Internal to src/run: the JSON state file a run folder holds for a box-level baseline
// (RUN/model.json) or an ensemble (RUN/ensemble.json), read and checked the same way.
#include <nlohmann/json.hpp>

#include <string>

namespace toi::run {

// Parses `path` and checks that it is a JSON object of `format` and `version`. `noun` names the
// file in messages ("baseline model", "ensemble"). Throws toi::Error naming the file when it is
// missing ("train the run first"), is not JSON, or is of another format or version.
nlohmann::json read_state_file(const std::string& path, const std::string& format, int version,
                               const std::string& noun);

}  // namespace toi::run
