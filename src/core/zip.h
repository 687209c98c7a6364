#pragma once
// A strict, read-only index of a zip archive held in memory: the container of PyTorch files
// (toi checkpoints, torch.save `.pth` files, TorchScript modules). PyTorch's own reader skips
// the CRC-32 checks, so a flipped bit in a tensor's data loads silently; this index checks the
// whole container and the CRC-32 of every stored entry before anything is unpickled.
// Standard library only (fuzzed by fuzz/fuzz_checkpoint.cpp).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace toi {

struct ZipEntry {
  std::string name;
  uint16_t method = 0;      // 0 = stored (what PyTorch writes), 8 = deflated
  uint32_t crc32 = 0;       // from the central directory
  uint64_t data_offset = 0; // where the entry's (compressed) bytes start in the archive
  uint64_t compressed_size = 0;
  uint64_t size = 0;        // uncompressed
  bool crc_checked = false; // stored entries: CRC-32 of the data verified
};

// Parses the archive `bytes` (end of central directory, zip64 records, every central and local
// header) and verifies: every entry lies inside the archive before the central directory, the
// local header names the same file, names are unique and not empty, stored entries have equal
// sizes and their CRC-32 matches. Deflated entries are located but not inflated (crc_checked
// stays false). Throws toi::Error naming `origin` and what is wrong (e.g. "truncated",
// "CRC-32 mismatch in entry archive/data/0").
std::vector<ZipEntry> read_zip_index(std::string_view bytes, const std::string& origin);

// The bytes of `entry` inside `bytes` (as returned by read_zip_index over the same bytes).
std::string_view zip_entry_data(std::string_view bytes, const ZipEntry& entry);

// CRC-32 (ISO-HDLC, the zip polynomial) of `bytes`.
uint32_t crc32(std::string_view bytes);

// True when `bytes` start like a zip archive ("PK\3\4").
bool looks_like_zip(std::string_view bytes);

}  // namespace toi
