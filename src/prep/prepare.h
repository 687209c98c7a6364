#pragma once
// `toi prepare`: fills a cache (prep/cache.h) for every frame clips need, in parallel,
// resumable: each file is written atomically and recorded in the manifest with its content hash
// and the hash of the parameters that made it; a re-run skips entries that are present and
// valid, recomputes the rest.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "data/config.h"
#include "prep/config.h"
#include "prep/semantic.h"

namespace toi::prep {

struct PrepareRequest {
  std::string raw_dir;          // KITTI raw root (2011_09_26/2011_09_26_drive_XXXX_sync)
  std::string annotations_dir;  // annotation folder (data.format)
  std::string out_dir;          // the cache
  // Sharded preparation (`toi prepare --shard I/N`): only the drives at positions I, I + N, ...
  // of the drives with images (in id order), into a cache of their own; merge_caches() joins
  // the N shards into the cache one unsharded run makes.
  int shard_index = 0;
  int shard_count = 1;
};

struct PrepareHooks {
  // Builds the segmenter for `torchscript:FILE` (prep/torchscript_segmenter.h); without it such
  // a source is an error. Arguments: FILE, threads.
  std::function<std::unique_ptr<Segmenter>(const std::string&, int)> make_segmenter;
  // Called after each finished frame task with the number done so far (tests use it to stop a
  // run abruptly).
  std::function<void(int64_t)> on_task_done;
  bool progress = true;           // progress bar with rate and ETA on stderr
  int manifest_flush_every = 50;  // tasks between atomic manifest updates
};

struct PrepareSummary {
  int64_t frames = 0;    // frame entries the clips need
  int64_t computed = 0;  // files written this run
  int64_t skipped = 0;   // files already present and valid
};

// Prepares the cache. Frames needed: for each annotated frame t of each drive (with images),
// t - T + 1 .. t clamped at 0 (T = data.clip_length); flow needs t - 1 as well. Throws
// toi::Error for bad inputs (missing images, bad label maps or lane files), naming the file.
PrepareSummary prepare(const PrepareRequest& request, const PrepConfig& prep,
                       const data::DataConfig& data, const PrepareHooks& hooks = {});

// "I/N" -> {I, N}; throws toi::Error unless 0 <= I < N.
std::pair<int, int> parse_shard(const std::string& spec);

// `toi prepare --merge SHARD... --out CACHE`: copies every file of the N complete shards of one
// preparation (each `--shard I/N` exactly once, same settings and inputs, disjoint drives) into
// out_dir, each checked against its shard's content hash, and writes the union manifest last
// (atomically): the same manifest.json, byte for byte, as one unsharded run. Throws toi::Error
// naming the shard that is missing, incomplete, or prepared with other settings.
PrepareSummary merge_caches(const std::vector<std::string>& shard_dirs, const std::string& out_dir);

}  // namespace toi::prep
