#pragma once
// The check of the checkpoint container reader (src/model/checkpoint_format.h, src/core/zip.h),
// shared by fuzz_checkpoint and the regression tests; torch-free like the reader itself (the
// tensors inside model.pth are unpickled by LibTorch-side code only after this check passed).
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "checks.h"
#include "core/zip.h"
#include "model/checkpoint_format.h"

namespace toi::fuzz {

// Every entry of an index lies inside `bytes`, names are unique and stored entries match their
// CRC-32.
inline void check_zip_entries(std::string_view bytes, const std::vector<ZipEntry>& entries) {
  std::set<std::string> names;
  for (const auto& e : entries) {
    check(!e.name.empty() && names.insert(e.name).second, "zip: entry names are unique and not empty");
    check(e.data_offset <= bytes.size() && e.compressed_size <= bytes.size() - e.data_offset,
          "zip: entry data lie inside the archive", e.name);
    if (e.method == 0) {
      check(e.crc_checked && e.size == e.compressed_size, "zip: stored entries are CRC-checked", e.name);
      check(crc32(zip_entry_data(bytes, e)) == e.crc32, "zip: a CRC-checked entry matches its CRC-32", e.name);
    } else {
      check(e.method == 8 && !e.crc_checked, "zip: only stored and deflated entries", e.name);
    }
  }
}

// A checkpoint file: toi::Error naming the input, or a header whose records lie inside the input,
// of this build's version; the model.pth record, when it is a zip, indexes cleanly or fails the
// same way (what load_checkpoint does next).
inline void check_checkpoint(std::string_view bytes) {
  rows_or_error([&] {
    const std::vector<ZipEntry> entries = read_zip_index(bytes, kOrigin);
    check_zip_entries(bytes, entries);
  });
  rows_or_error([&] {
    const model::CheckpointHeader h = model::read_checkpoint_header(bytes, kOrigin);
    check(h.version == model::kCheckpointVersion, "checkpoint: the version is this build's");
    check(h.model_bytes.data() >= bytes.data() &&
              h.model_bytes.data() + h.model_bytes.size() <= bytes.data() + bytes.size(),
          "checkpoint: model.pth is a view into the file");
    check(h.config_yaml.size() + h.training_state.size() + h.model_bytes.size() <= bytes.size(),
          "checkpoint: records fit in the file");
    if (looks_like_zip(h.model_bytes)) check_zip_entries(h.model_bytes, read_zip_index(h.model_bytes, kOrigin));
  });
}

}  // namespace toi::fuzz
