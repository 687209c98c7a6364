#pragma once
// The container of a toi checkpoint, without LibTorch (so that it can be fuzzed): a zip archive
// (PyTorch's container, every entry stored, each under one top folder, e.g. `ckpt/version`)
// holding
//   version             the format version (kCheckpointVersion), text
//   config.yaml         the resolved experiment config given by the caller
//   training_state.bin  opaque bytes given by the caller (optimiser, epoch, ...)
//   model.pth           the model's parameters and buffers as a torch.save-compatible state dict
// Integrity: the zip's CRC-32 of every entry is verified on read (core/zip.h), so a truncated or
// bit-flipped checkpoint is an error naming the file, never silently different weights.
#include <cstdint>
#include <string>
#include <string_view>

namespace toi::model {

constexpr int kCheckpointVersion = 1;

constexpr const char* kCheckpointVersionRecord = "version";
constexpr const char* kCheckpointConfigRecord = "config.yaml";
constexpr const char* kCheckpointTrainingRecord = "training_state.bin";
constexpr const char* kCheckpointModelRecord = "model.pth";

struct CheckpointHeader {
  int version = 0;
  std::string config_yaml;
  std::string training_state;
  std::string_view model_bytes;  // the model.pth entry, a view into the checkpoint's bytes
};

// Reads and verifies the container of a checkpoint held in `bytes` (read_zip_index: structure
// and CRC-32 of every entry; one top folder; the four records, stored; the version). Throws
// toi::Error naming `origin` ("not a toi checkpoint", "truncated", "CRC-32 mismatch ...").
CheckpointHeader read_checkpoint_header(std::string_view bytes, const std::string& origin);

}  // namespace toi::model
