#include "data/split.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"

namespace toi::data {
namespace {

// Uniform integer in [0, n) without modulo bias (rejection of the short top range).
uint64_t uniform_below(uint64_t n, uint64_t& state) {
  const uint64_t threshold = (0 - n) % n;  // 2^64 mod n
  for (;;) {
    const uint64_t x = splitmix64_next(state);
    if (x >= threshold) return x % n;
  }
}

// Fisher-Yates shuffle driven by splitmix64: identical on every platform and library.
template <class T>
void shuffle(std::vector<T>& items, uint64_t seed) {
  uint64_t state = seed;
  for (size_t i = items.size(); i > 1; --i) {
    const size_t j = static_cast<size_t>(uniform_below(i, state));
    std::swap(items[i - 1], items[j]);
  }
}

size_t train_count(double fraction, size_t n) {
  return static_cast<size_t>(std::llround(fraction * static_cast<double>(n)));
}

// Every (drive, annotated frame), sorted; `scored` = only the scored drives' (not train_only),
// `train_only` = only the others'.
enum class Which { kAll, kScored, kTrainOnly };
std::vector<ClipKey> all_keys(const std::vector<Drive>& drives, Which which = Which::kAll) {
  std::vector<ClipKey> keys;
  for (const auto& d : drives) {
    if ((which == Which::kScored && d.train_only()) || (which == Which::kTrainOnly && !d.train_only())) continue;
    for (int f : d.annotated_frames()) keys.emplace_back(d.id, f);
  }
  std::sort(keys.begin(), keys.end());
  return keys;
}

Split read_split_lines(const std::string& path, std::map<ClipKey, long>& seen);

}  // namespace

uint64_t splitmix64_next(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

Split make_split(const std::vector<Drive>& drives, const DataConfig& config) {
  if (!(config.train_fraction > 0 && config.train_fraction < 1)) {
    throw Error("data.train_fraction: expected a value in (0, 1), got " +
                std::to_string(config.train_fraction));
  }
  const uint64_t seed = static_cast<uint64_t>(static_cast<int64_t>(config.split_seed));
  Split split;
  if (config.split == "frames") {
    std::vector<ClipKey> keys = all_keys(drives, Which::kScored);
    shuffle(keys, seed);
    const size_t n_train = train_count(config.train_fraction, keys.size());
    split.train.assign(keys.begin(), keys.begin() + static_cast<long>(n_train));
    split.test.assign(keys.begin() + static_cast<long>(n_train), keys.end());
  } else if (config.split == "drives") {
    std::vector<std::string> ids;
    for (const auto& d : drives)
      if (!d.train_only()) ids.push_back(d.id);
    std::sort(ids.begin(), ids.end());
    std::set<std::string> test;
    if (!config.test_drives.empty()) {
      for (const auto& id : config.test_drives) {
        if (!std::binary_search(ids.begin(), ids.end(), id))
          throw Error("data.test_drives: drive '" + id + "' is not among the scored drives (--annotations)");
        test.insert(id);
      }
    } else {
      if (ids.size() < 2) throw Error("split by drives: expected at least 2 drives, got " + std::to_string(ids.size()));
      shuffle(ids, seed);
      const size_t n_train = std::clamp<size_t>(train_count(config.train_fraction, ids.size()), 1, ids.size() - 1);
      test.insert(ids.begin() + static_cast<long>(n_train), ids.end());
    }
    for (const auto& key : all_keys(drives, Which::kScored)) (test.count(key.first) ? split.test : split.train).push_back(key);
  } else {
    throw Error("data.split: expected frames or drives, got '" + config.split + "'");
  }
  const std::vector<ClipKey> extra = all_keys(drives, Which::kTrainOnly);  // data.sources: train
  split.train.insert(split.train.end(), extra.begin(), extra.end());
  std::sort(split.train.begin(), split.train.end());
  std::sort(split.test.begin(), split.test.end());
  return split;
}

Split resolve_split(const std::vector<Drive>& drives, const DataConfig& config) {
  if (config.split_file.empty()) return make_split(drives, config);
  std::map<ClipKey, long> lines;
  Split split = read_split_lines(config.split_file, lines);
  const std::vector<ClipKey> keys = all_keys(drives);
  for (const auto& [key, line] : lines) {
    if (!std::binary_search(keys.begin(), keys.end(), key)) {
      throw Error(config.split_file, line,
                  "expected an annotated frame of the loaded drives, got drive " + key.first +
                      " frame " + std::to_string(key.second));
    }
  }
  return split;
}

void write_split(const Split& split, const std::string& path, const std::string& comment) {
  std::ostringstream out;
  out << "# toi split: one clip a line, `train|test DRIVE FRAME` (FRAME = the clip's last, "
         "annotated frame)\n";
  out << "# train " << split.train.size() << ", test " << split.test.size() << "\n";
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
  for (const auto& [drive, frame] : split.train) out << "train " << drive << " " << frame << "\n";
  for (const auto& [drive, frame] : split.test) out << "test " << drive << " " << frame << "\n";
  atomic_write(path, out.str());
}

namespace {
// read_split, also returning the line of every key.
Split read_split_lines(const std::string& path, std::map<ClipKey, long>& seen) {
  const std::string text = read_file(path);
  Split split;
  for (const auto& line : split_lines(text)) {
    auto f = split_fields(line.text);
    if (f[0].front() == '#') continue;
    if (f.size() != 3) {
      throw Error(path, line.number,
                  "expected 3 columns (train|test DRIVE FRAME), got " + std::to_string(f.size()));
    }
    if (f[0] != "train" && f[0] != "test")
      throw Error(path, line.number, "expected 'train' or 'test', got '" + std::string(f[0]) + "'");
    const long frame = parse_int(f[2], path, line.number, "frame");
    if (frame < 0) throw Error(path, line.number, "expected a non-negative frame, got " + std::string(f[2]));
    ClipKey key{std::string(f[1]), static_cast<int>(frame)};
    auto [it, fresh] = seen.emplace(key, line.number);
    if (!fresh) {
      throw Error(path, line.number,
                  "drive " + key.first + " frame " + std::to_string(frame) +
                      " already listed on line " + std::to_string(it->second));
    }
    (f[0] == "train" ? split.train : split.test).push_back(std::move(key));
  }
  std::sort(split.train.begin(), split.train.end());
  std::sort(split.test.begin(), split.test.end());
  return split;
}
}  // namespace

Split read_split(const std::string& path) {
  std::map<ClipKey, long> lines;
  return read_split_lines(path, lines);
}

}  // namespace toi::data
