#pragma once
// The data of a training or evaluation run: drives, the split, clips of each side, and the
// prepared cache when one is given.
#include <memory>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "data/split.h"
#include "data/types.h"
#include "prep/cache.h"

namespace toi::train {

struct DataSources {
  std::string annotations_dir;  // required
  std::string raw_dir;          // KITTI raw root or empty (image-free)
  std::string cache_dir;        // prepared cache or empty
};

struct RunData {
  std::vector<data::Drive> drives;
  data::Split split;
  std::vector<data::Clip> train_clips;  // clips of split.train that have at least one object
  std::vector<data::Clip> test_clips;   // clips of split.test that have at least one object
  std::unique_ptr<prep::PreparedCache> cache;  // null without --cache
  int64_t empty_clips = 0;              // clips dropped for having no object
};

// Loads the drives (data::load_sources: --annotations and data.sources), computes the split (or reads `split_file` when not empty) and builds the
// clips. Throws toi::Error when a split key names a drive or frame that was not loaded.
RunData load_run_data(const ExperimentConfig& config, const DataSources& sources,
                      const std::string& split_file = "");

// Clips of the given (drive, end frame) keys (objects-less clips dropped, counted in `empty`).
std::vector<data::Clip> clips_of(const std::vector<data::Drive>& drives,
                                 const std::vector<data::ClipKey>& keys,
                                 const data::DataConfig& config, int64_t* empty = nullptr);

// "14 drives", or "12 drives + 8 of data.sources (training only)": what a log line names.
std::string drives_text(const std::vector<data::Drive>& drives);

// Pointers to every clip, in order (the batch builder's input type).
std::vector<const data::Clip*> pointers(const std::vector<data::Clip>& clips);

// Drive ids of the test side of a split (sorted, unique).
std::vector<std::string> drives_of(const std::vector<data::ClipKey>& keys);

}  // namespace toi::train
