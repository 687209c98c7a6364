// Sharded `toi prepare`: two shards of three tiny drives, merged, give the cache (manifest and
// every file, byte for byte) of one unsharded run; incomplete or mismatched shard sets are
// refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "prep/cache.h"
#include "prep/prepare.h"
#include "prep_fixture.h"
#include "test_util.h"

namespace toi::prep {
namespace {

namespace fs = std::filesystem;

struct ShardedSet : ::testing::Test {
  void SetUp() override {
    test::write_drive(root(), "0001", 6, 64, 40, {2, 5}, 1);
    test::write_drive(root(), "0002", 5, 64, 40, {4}, 2);
    test::write_drive(root(), "0003", 4, 64, 40, {1, 3}, 3);
    config.input_size = 32;
    config.semantic = "none";
    config.lanes = "detect";
    config.threads = 2;
    data.clip_length = 3;
    hooks.progress = false;
  }
  std::string root() const { return tmp.str(); }
  PrepareRequest request(const std::string& out, int index = 0, int count = 1) const {
    PrepareRequest r{root() + "/raw", root() + "/annotations", out};
    r.shard_index = index;
    r.shard_count = count;
    return r;
  }
  test::TempDir tmp;
  PrepConfig config;
  data::DataConfig data;
  PrepareHooks hooks;
};

// Every file of a cache (manifest included) -> its bytes' hash.
std::map<std::string, std::string> files_of(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      out[fs::relative(e.path(), dir).string()] = fnv1a_hex(read_file(e.path().string()));
  return out;
}

TEST_F(ShardedSet, TwoShardsMergeIntoTheUnshardedCache) {
  prepare(request(tmp / "whole"), config, data, hooks);
  const auto s0 = prepare(request(tmp / "s0", 0, 2), config, data, hooks);
  const auto s1 = prepare(request(tmp / "s1", 1, 2), config, data, hooks);
  EXPECT_EQ(PreparedCache::open(tmp / "s0").drives(), (std::vector<std::string>{"0001", "0003"}));
  EXPECT_EQ(PreparedCache::open(tmp / "s1").drives(), (std::vector<std::string>{"0002"}));
  EXPECT_TRUE(check_cache(tmp / "s0").empty());
  EXPECT_TRUE(check_cache(tmp / "s1").empty());

  const auto merged = merge_caches({tmp / "s1", tmp / "s0"}, tmp / "merged");  // any order
  EXPECT_EQ(merged.frames, s0.frames + s1.frames);
  EXPECT_TRUE(check_cache(tmp / "merged").empty());
  EXPECT_EQ(read_file(tmp / "merged/manifest.json"), read_file(tmp / "whole/manifest.json"));
  EXPECT_EQ(files_of(tmp / "merged"), files_of(tmp / "whole"));
}

TEST_F(ShardedSet, MergeRefusesIncompleteOrMismatchedShardSets) {
  prepare(request(tmp / "s0", 0, 2), config, data, hooks);
  prepare(request(tmp / "s1", 1, 2), config, data, hooks);
  prepare(request(tmp / "whole"), config, data, hooks);
  EXPECT_THROW(merge_caches({tmp / "s0"}, tmp / "m1"), Error);                // 1/2 missing
  EXPECT_THROW(merge_caches({tmp / "s0", tmp / "s0"}, tmp / "m2"), Error);    // 0/2 twice
  EXPECT_THROW(merge_caches({tmp / "s0", tmp / "whole"}, tmp / "m3"), Error); // not a shard
  PrepConfig other = config;
  other.input_size = 48;
  prepare(request(tmp / "s1_other", 1, 2), other, data, hooks);
  try {
    merge_caches({tmp / "s0", tmp / "s1_other"}, tmp / "m4");
    FAIL() << "shards of other settings merged";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("prepared with another run"), std::string::npos) << e.what();
  }
}

TEST(ParseShard, AcceptsIOverNAndRefusesTheRest) {
  EXPECT_EQ(parse_shard("1/3"), std::make_pair(1, 3));
  for (const char* bad : {"3/3", "-1/2", "1", "a/2", "1/0", "1/2x", ""})
    EXPECT_THROW(parse_shard(bad), Error) << bad;
}

}  // namespace
}  // namespace toi::prep
