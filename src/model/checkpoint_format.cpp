#include "model/checkpoint_format.h"

#include <map>

#include "core/error.h"
#include "core/zip.h"

namespace toi::model {

CheckpointHeader read_checkpoint_header(std::string_view bytes, const std::string& origin) {
  if (!looks_like_zip(bytes)) throw Error(origin, 0, "not a toi checkpoint (expected a zip archive)");
  const std::vector<ZipEntry> entries = read_zip_index(bytes, origin);
  if (entries.empty()) throw Error(origin, 0, "not a toi checkpoint (an empty zip archive)");
  // PyTorch's writer puts every record under one top folder (named after the archive).
  const std::string& first = entries.front().name;
  const size_t slash = first.find('/');
  if (slash == std::string::npos || slash == 0)
    throw Error(origin, 0, "not a toi checkpoint: entry '" + first + "' is not inside a top folder");
  const std::string prefix = first.substr(0, slash + 1);
  std::map<std::string, const ZipEntry*> records;
  for (const auto& e : entries) {
    if (e.name.compare(0, prefix.size(), prefix) != 0)
      throw Error(origin, 0, "not a toi checkpoint: entry '" + e.name + "' is outside the folder " + prefix);
    records[e.name.substr(prefix.size())] = &e;
  }
  auto record = [&](const char* name) -> std::string_view {
    auto it = records.find(name);
    if (it == records.end()) throw Error(origin, 0, std::string("not a toi checkpoint: no '") + name + "' entry");
    if (!it->second->crc_checked)
      throw Error(origin, 0, std::string("not a toi checkpoint: entry '") + name + "' is compressed (toi stores them)");
    return zip_entry_data(bytes, *it->second);
  };
  CheckpointHeader header;
  const std::string_view version = record(kCheckpointVersionRecord);
  // The version is a decimal number, optionally followed by a newline (as PyTorch writes it).
  std::string_view digits = version;
  if (!digits.empty() && digits.back() == '\n') digits.remove_suffix(1);
  if (digits.empty() || digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string_view::npos)
    throw Error(origin, 0, "checkpoint version record is not a number");
  header.version = std::stoi(std::string(digits));
  if (header.version != kCheckpointVersion)
    throw Error(origin, 0, "checkpoint format version " + std::string(digits) + " (this build reads " +
                               std::to_string(kCheckpointVersion) + ")");
  header.config_yaml = std::string(record(kCheckpointConfigRecord));
  header.training_state = std::string(record(kCheckpointTrainingRecord));
  header.model_bytes = record(kCheckpointModelRecord);
  return header;
}

}  // namespace toi::model
