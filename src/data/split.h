#pragma once
// Train/test splits: the paper's seeded random frame split (about 82.4 % train) and a by-drive
// split. Both are written to and read from a small text file (`train|test DRIVE FRAME` a line)
// so that runs are reproducible.
#include <cstdint>
#include <string>
#include <vector>

#include "data/config.h"
#include "data/types.h"

namespace toi::data {

struct Split {
  std::vector<ClipKey> train;  // (drive id, end frame), sorted
  std::vector<ClipKey> test;
};

// Computes the split named by config.split over every annotated frame of `drives`:
//   frames: the paper's random frame split. Every (drive, annotated frame) in sorted order is
//           shuffled (Fisher-Yates driven by splitmix64 seeded with config.split_seed, so the
//           result depends on nothing but the seed and the frames); the first
//           round(train_fraction * N) are train. 9,858 frames at 0.824 -> 8,123 : 1,735.
//   drives: whole drives. config.test_drives (ids that must exist) are test, the rest train;
//           when empty, the drive ids are shuffled by the seed and the first
//           round(train_fraction * D) (at least 1, and at least 1 left for test) are train.
// Both split only the scored drives; every frame of a train_only drive (data.sources) is train.
// train_fraction must be in (0, 1).
Split make_split(const std::vector<Drive>& drives, const DataConfig& config);

// The split of a run: read from config.split_file when set (every key must be an annotated
// frame of `drives`, else toi::Error naming the file and line), else make_split.
Split resolve_split(const std::vector<Drive>& drives, const DataConfig& config);

// The file: comment lines starting with '#', then one `train|test DRIVE FRAME` a line (train
// first, each sorted). `comment` (may hold newlines) is written as '#' lines after the header.
void write_split(const Split& split, const std::string& path,
                 const std::string& comment = "");  // atomic
// Throws toi::Error(file, line) on a bad line, a repeated key, or a key in both sets.
Split read_split(const std::string& path);

// splitmix64 (Steele, Lea, Flood 2014): advances `state` and returns the next 64-bit value.
// From state 0: 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4, ...
uint64_t splitmix64_next(uint64_t& state);

}  // namespace toi::data
