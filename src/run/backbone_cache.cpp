#include "run/backbone_cache.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <set>
#include <cstring>

#include "core/error.h"
#include "core/fs.h"

namespace toi::run {
namespace {

constexpr char kMagic[8] = {'T', 'O', 'I', 'M', 'A', 'P', '1', '\0'};
constexpr size_t kHeaderBytes = sizeof(kMagic) + 3 * sizeof(int32_t);
constexpr int64_t kComputeChunk = 64;  // images per backbone_maps call (bounds peak memory)

const char* kind_name(int kind) { return model::backbone_kind_name(static_cast<model::BackboneKind>(kind)); }

std::string tensor_bytes_hash(const torch::Tensor& t) {
  const auto c = t.detach().to(torch::kCPU).contiguous();
  return fnv1a_hex(std::string_view(static_cast<const char*>(c.data_ptr()),
                                    c.numel() * c.element_size()));
}

// The backbones' parameters and buffers, one line per kind (hashed below).
std::string backbone_parameters_digest(const model::ImportanceNet& net) {
  std::string digest;
  for (auto kind : {model::BackboneKind::kFrame, model::BackboneKind::kFlow,
                    model::BackboneKind::kSemantic}) {
    auto bb = net->backbone(kind);
    if (bb.is_empty()) continue;
    digest += kind_name(static_cast<int>(kind));
    for (const auto& p : bb->named_parameters()) digest += " " + p.key() + ":" + tensor_bytes_hash(p.value());
    for (const auto& b : bb->named_buffers()) digest += " " + b.key() + ":" + tensor_bytes_hash(b.value());
    digest += "\n";
  }
  return digest;
}

}  // namespace

std::string backbone_parameters_hash(const model::ImportanceNet& net) {
  return fnv1a_hex(backbone_parameters_digest(net));
}

std::string backbone_weights_hash(const model::ImportanceNet& net) {
  const auto& cfg = net->config();
  std::string digest = "input_size=" + std::to_string(cfg.input_size) +
                       " width=" + std::to_string(cfg.backbone_width) +
                       " precision=" + cfg.precision +
                       " channels_last=" + std::to_string(cfg.channels_last) + "\n";
  digest += backbone_parameters_digest(net);
  if (net->has_int8_backbones()) digest += "int8 " + net->int8_signature() + "\n";
  return fnv1a_hex(digest);
}

void write_map_file(const std::string& path, const torch::Tensor& map) {
  if (map.dim() != 3) throw Error(path, 0, "a backbone map must be [C, h, w]");
  const auto half = map.detach().to(torch::kCPU).to(torch::kHalf).contiguous();
  std::string bytes(kMagic, sizeof(kMagic));
  for (int d = 0; d < 3; ++d) {
    const int32_t v = static_cast<int32_t>(map.size(d));
    bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  bytes.append(static_cast<const char*>(half.data_ptr()), half.numel() * half.element_size());
  atomic_write(path, bytes);
}

torch::Tensor read_map_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(path, 0, "cannot open backbone map file");
  struct stat st {};
  if (::fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(kHeaderBytes)) {
    ::close(fd);
    throw Error(path, 0, "backbone map file is truncated (shorter than its header)");
  }
  const size_t size = static_cast<size_t>(st.st_size);
  void* data = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (data == MAP_FAILED) throw Error(path, 0, "cannot mmap backbone map file");
  const char* bytes = static_cast<const char*>(data);
  auto fail = [&](const std::string& what) {
    ::munmap(data, size);
    throw Error(path, 0, what);
  };
  if (std::memcmp(bytes, kMagic, sizeof(kMagic)) != 0) fail("not a backbone map file (bad magic)");
  int32_t dims[3];
  std::memcpy(dims, bytes + sizeof(kMagic), sizeof dims);
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0) fail("backbone map file has a bad shape");
  const size_t expected = kHeaderBytes + size_t(dims[0]) * dims[1] * dims[2] * 2;
  if (size != expected)
    fail("backbone map file has " + std::to_string(size) + " bytes, expected " +
         std::to_string(expected) + " (truncated or corrupt)");
  torch::Tensor out =
      torch::from_blob(const_cast<char*>(bytes + kHeaderBytes), {dims[0], dims[1], dims[2]},
                       torch::kHalf)
          .to(torch::kFloat);  // copies out of the mapping
  ::munmap(data, size);
  if (!torch::isfinite(out).all().item<bool>()) throw Error(path, 0, "backbone map holds NaN/Inf");
  return out;
}

BackboneMapCache::BackboneMapCache(model::ImportanceNet net, const BatchBuilder& builder,
                                   BackboneCacheOptions options)
    : net_(std::move(net)), builder_(builder), options_(std::move(options)) {
  if (!options_.disk_dir.empty()) weights_hash_ = backbone_weights_hash(net_);
}

std::string BackboneMapCache::disk_path(const Key& key) const {
  char frame[16];
  std::snprintf(frame, sizeof frame, "%010d", std::get<1>(key));
  return options_.disk_dir + "/" + weights_hash_ + "/" + std::get<0>(key) + "/" +
         kind_name(std::get<2>(key)) + "/" + frame + ".f16";
}

torch::Tensor BackboneMapCache::store_on_disk(const Key& key, const torch::Tensor& map) {
  write_map_file(disk_path(key), map);
  // What a later run reads back: the fp16-rounded map. Using it now as well keeps a run that
  // computes a map and a resumed run that reads it from disk bit-identical.
  return map.to(torch::kHalf).to(torch::kFloat);
}

void BackboneMapCache::insert(const Key& key, torch::Tensor map) {
  lru_.push_front(key);
  stats_.memory_bytes += map.numel() * static_cast<int64_t>(sizeof(float));
  entries_[key] = {std::move(map), lru_.begin()};
  const int64_t limit = options_.memory_mb * 1024 * 1024;
  while (options_.memory_mb > 0 && stats_.memory_bytes > limit && lru_.size() > 1) {
    auto it = entries_.find(lru_.back());
    stats_.memory_bytes -= it->second.map.numel() * static_cast<int64_t>(sizeof(float));
    entries_.erase(it);
    lru_.pop_back();
    ++stats_.evicted;
  }
}

torch::Tensor BackboneMapCache::get(const std::string& drive_id, int frame,
                                    model::BackboneKind kind) {
  const Key key{drive_id, frame, static_cast<int>(kind)};
  auto it = entries_.find(key);
  if (it != entries_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    ++stats_.hits;
    return it->second.map;
  }
  if (!options_.disk_dir.empty() && file_exists(disk_path(key))) {
    auto map = read_map_file(disk_path(key));
    ++stats_.disk_hits;
    insert(key, map);
    return map;
  }
  auto bb = net_->backbone(kind);
  if (bb.is_empty())
    throw Error("run::backbone_cache", 0,
                std::string("the model has no ") + kind_name(static_cast<int>(kind)) + " backbone");
  if (bb->is_training())
    throw Error("run::backbone_cache", 0,
                "cached backbone maps need the backbones in eval mode (frozen or evaluating)");
  torch::NoGradGuard no_grad;
  auto map = net_->backbone_maps(kind, builder_.image(drive_id, frame, kind).unsqueeze(0))[0];
  ++stats_.computed;
  if (!options_.disk_dir.empty()) map = store_on_disk(key, map);
  insert(key, map);
  return map;
}

void BackboneMapCache::ensure(const std::vector<Key>& keys) {
  // Missing keys that are not on disk either, grouped by kind, computed in chunks: one backbone
  // call for many frames instead of one call per frame.
  std::map<int, std::vector<Key>> todo;
  std::set<Key> seen;
  for (const auto& key : keys) {
    if (entries_.count(key) || !seen.insert(key).second) continue;
    if (!options_.disk_dir.empty() && file_exists(disk_path(key))) continue;  // get() reads it
    todo[std::get<2>(key)].push_back(key);
  }
  torch::NoGradGuard no_grad;
  for (const auto& [kind_int, list] : todo) {
    const auto kind = static_cast<model::BackboneKind>(kind_int);
    auto bb = net_->backbone(kind);
    if (bb.is_empty())
      throw Error("run::backbone_cache", 0,
                  std::string("the model has no ") + kind_name(kind_int) + " backbone");
    if (bb->is_training())
      throw Error("run::backbone_cache", 0,
                  "cached backbone maps need the backbones in eval mode (frozen or evaluating)");
    for (size_t start = 0; start < list.size(); start += kComputeChunk) {
      const size_t end = std::min(list.size(), start + kComputeChunk);
      std::vector<torch::Tensor> images;
      for (size_t i = start; i < end; ++i)
        images.push_back(builder_.image(std::get<0>(list[i]), std::get<1>(list[i]), kind));
      const auto maps = net_->backbone_maps(kind, torch::stack(images));
      for (size_t i = start; i < end; ++i) {
        auto map = maps[static_cast<int64_t>(i - start)].clone();
        ++stats_.computed;
        if (!options_.disk_dir.empty()) map = store_on_disk(list[i], map);
        insert(list[i], std::move(map));
      }
    }
  }
}

void BackboneMapCache::fill(TrainBatch& batch, const std::vector<const data::Clip*>& clips,
                            const InputNeeds& needs) {
  std::vector<Key> keys;
  for (const auto* c : clips) {
    if (needs.frames)
      for (int f : c->frames) {
        keys.emplace_back(c->drive_id, f, static_cast<int>(model::BackboneKind::kFrame));
        if (needs.flows) keys.emplace_back(c->drive_id, f, static_cast<int>(model::BackboneKind::kFlow));
      }
    if (needs.semantic)
      keys.emplace_back(c->drive_id, c->end_frame, static_cast<int>(model::BackboneKind::kSemantic));
  }
  ensure(keys);
  // get() returns each map by reference-counted tensor, so an LRU eviction while this batch is
  // assembled cannot take a map the batch already holds.
  const int64_t b = static_cast<int64_t>(clips.size());
  if (needs.frames) {
    std::vector<torch::Tensor> frame_maps, flow_maps;
    for (const auto* c : clips)
      for (int f : c->frames) {
        frame_maps.push_back(get(c->drive_id, f, model::BackboneKind::kFrame));
        if (needs.flows) flow_maps.push_back(get(c->drive_id, f, model::BackboneKind::kFlow));
      }
    const int64_t t = static_cast<int64_t>(clips[0]->frames.size());
    auto stack = [&](const std::vector<torch::Tensor>& maps) {
      auto s = torch::stack(maps);
      return s.view({b, t, s.size(1), s.size(2), s.size(3)});
    };
    batch.inputs.frame_maps = stack(frame_maps);
    if (needs.flows) batch.inputs.flow_maps = stack(flow_maps);
  }
  if (needs.semantic) {
    std::vector<torch::Tensor> sem;
    for (const auto* c : clips)
      sem.push_back(get(c->drive_id, c->end_frame, model::BackboneKind::kSemantic));
    batch.inputs.semantic_maps = torch::stack(sem);
  }
}

}  // namespace toi::run
