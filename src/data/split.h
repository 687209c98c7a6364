#pragma once
// Train/test splits: the paper's seeded random frame split (about 82.4 % train) and a by-drive
// split. Both are written to and read from a small text file (`train|test DRIVE FRAME` a line)
// so that runs are reproducible.
#include <string>
#include <vector>

#include "data/config.h"
#include "data/types.h"

namespace toi::data {

struct Split {
  std::vector<ClipKey> train;  // (drive id, end frame), sorted
  std::vector<ClipKey> test;
};

// Computes the split named by config.split over every annotated frame of `drives`.
Split make_split(const std::vector<Drive>& drives, const DataConfig& config);

void write_split(const Split& split, const std::string& path);  // atomic
Split read_split(const std::string& path);                        // throws toi::Error(file, line)

}  // namespace toi::data
