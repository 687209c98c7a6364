#pragma once
// Frozen-backbone maps computed once per frame and reused by every clip that contains the frame
// (a clip shares 15 of its 16 frames with its neighbour): an in-memory LRU keyed by
// (drive, frame, stream), and optionally a disk cache of fp16 files read through mmap.
//
// Valid only while the backbones do not change and run in eval mode (frozen training, and every
// evaluation): the maps are then a pure function of the image. The disk folder is keyed by a
// hash of the backbones' weights, so a cache of other weights is never read.
//
// Disk file (one per map): DIR/<weights hash>/<drive>/<stream>/<frame %010d>.f16 =
//   8-byte magic "TOIMAP1\0", 3 x int32 (C, h, w), then C*h*w IEEE half values, little-endian.
#include <torch/torch.h>

#include <cstdint>
#include <list>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "model/importance_net.h"
#include "run/batch_builder.h"

namespace toi::run {

struct BackboneCacheOptions {
  int64_t memory_mb = 4096;   // LRU bound of the in-memory maps (fp32); 0 = unbounded
  std::string disk_dir;       // fp16 disk cache root; empty = memory only
};

struct BackboneCacheStats {
  int64_t hits = 0;         // maps served from memory
  int64_t disk_hits = 0;    // maps read from disk
  int64_t computed = 0;     // maps computed by a backbone
  int64_t evicted = 0;      // maps dropped by the LRU bound
  int64_t memory_bytes = 0; // bytes held now
};

class BackboneMapCache {
 public:
  // net: the model whose backbones produce the maps (they must stay unchanged while the cache
  // lives); builder: loads the images of missing maps.
  BackboneMapCache(model::ImportanceNet net, const BatchBuilder& builder,
                   BackboneCacheOptions options);

  // Fills batch.inputs.frame_maps / flow_maps [B, T, C, h, w] and semantic_maps [B, C, h, w]
  // (per `needs`) for `clips`, computing each missing map once (no grad, backbones in eval
  // mode). The images fields stay undefined.
  void fill(TrainBatch& batch, const std::vector<const data::Clip*>& clips,
            const InputNeeds& needs);

  // The map of one frame of one stream: [C, h, w] fp32.
  torch::Tensor get(const std::string& drive_id, int frame, model::BackboneKind kind);

  const BackboneCacheStats& stats() const { return stats_; }
  const std::string& weights_hash() const { return weights_hash_; }

 private:
  using Key = std::tuple<std::string, int, int>;  // drive, frame, kind
  struct Entry {
    torch::Tensor map;
    std::list<Key>::iterator lru;
  };
  // Makes sure every key is in memory, computing missing ones in batches per kind.
  void ensure(const std::vector<Key>& keys);
  void insert(const Key& key, torch::Tensor map);
  torch::Tensor store_on_disk(const Key& key, const torch::Tensor& map);  // -> fp16-rounded map
  std::string disk_path(const Key& key) const;

  model::ImportanceNet net_;
  const BatchBuilder& builder_;
  BackboneCacheOptions options_;
  std::string weights_hash_;
  std::map<Key, Entry> entries_;
  std::list<Key> lru_;  // front = most recently used
  BackboneCacheStats stats_;
};

// FNV-1a (hex) over the backbones' input size, width, precision, memory format, every parameter
// and buffer, and the installed int8 backbones' signature: identifies what produced a cached map.
std::string backbone_weights_hash(const model::ImportanceNet& net);
// FNV-1a (hex) over the backbones' parameters and buffers alone (what an int8 calibration binds to).
std::string backbone_parameters_hash(const model::ImportanceNet& net);

// fp16 map files (the disk format above). write: atomic; read: mmap, validated, -> fp32 copy.
void write_map_file(const std::string& path, const torch::Tensor& map);  // map: [C, h, w]
torch::Tensor read_map_file(const std::string& path);                   // -> [C, h, w] fp32

}  // namespace toi::run
