// Truncated and bit-flipped inputs (issue 8): a user's PNG frame, every kind of prepared-cache
// entry, and a checkpoint's container. Each reader gives a toi::Error naming the file or, for a
// byte the format ignores, exactly the good file's result; never a crash or silent garbage
// (corrupt_util.h). The LibTorch-side readers (checkpoint tensors, .pth, TorchScript) are swept
// in corrupt_weights_test.cpp (test_reliability_torch).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <string>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "core/zip.h"
#include "corrupt_util.h"
#include "fuzz/checks_checkpoint.h"
#include "model/checkpoint_format.h"
#include "prep/cache.h"
#include "prep/flow.h"
#include "prep/prep_fixture.h"
#include "prep/prepare.h"
#include "test_util.h"

namespace toi {
namespace {

bool same_image(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// A user's frame (what `toi prepare` and `toi predict` read with prep::read_rgb): libpng checks
// the CRC of every critical chunk, so a flip in the header or the pixels is an error; a flip in
// an ancillary chunk may be ignored, and then the pixels are the same.
TEST(CorruptFile, PngFrameTruncatedOrBitFlippedIsAnErrorNamingItOrTheSamePixels) {
  test::TempDir dir;
  const cv::Mat bgr = test::textured_image(64, 48, 3);
  std::vector<uchar> encoded;
  ASSERT_TRUE(cv::imencode(".png", bgr, encoded));
  const std::string good(encoded.begin(), encoded.end());
  atomic_write(dir / "good.png", good);
  const cv::Mat reference = prep::read_rgb(dir / "good.png");
  const test::QuietStderr quiet;  // libpng's messages
  const auto counts = test::sweep(dir / "0000000000.png", good, [&](const std::string& p) {
    return same_image(prep::read_rgb(p), reference);
  }, /*truncation_must_fail=*/false, /*flip_must_fail=*/false, /*stride=*/97);
  EXPECT_GT(counts.variants, 150);
  EXPECT_GT(counts.errors, counts.variants * 3 / 4) << "most corruptions of a PNG must be detected";
}

// A prepared cache of one small drive (4 frames of 40 x 30, clips of 2, 16 px, lanes detected,
// no semantics).
std::string prepare_small_cache(const test::TempDir& dir) {
  test::write_drive(dir.str(), "0001", 4, 40, 30, {1, 3});
  prep::PrepConfig prep;
  prep.input_size = 16;
  prep.threads = 1;
  data::DataConfig data;
  data.clip_length = 2;
  prep::PrepareHooks hooks;
  hooks.progress = false;
  prep::prepare({dir / "raw", dir / "annotations", dir / "cache"}, prep, data, hooks);
  return dir / "cache";
}

// Every byte of a cache entry is covered by its content hash in manifest.json, and the reader
// checks it: every truncation and every flip of an rgb / flow PNG or of lanes.json is an error
// naming the file (libpng alone would let a flip in an ancillary chunk through, and a JSON
// number with a flipped digit would be silently different lanes).
TEST(CorruptFile, PreparedCacheEntryTruncatedOrBitFlippedIsAnErrorNamingIt) {
  test::TempDir dir;
  const std::string cache_dir = prepare_small_cache(dir);
  const prep::PreparedCache cache = prep::PreparedCache::open(cache_dir);
  const test::QuietStderr quiet;  // libpng's messages
  for (const char* kind : {"rgb", "flow"}) {
    const std::string path = cache.path("0001", kind, 1);
    const std::string good = read_file(path);
    const cv::Mat reference = std::string(kind) == "rgb" ? cache.rgb("0001", 1) : cache.flow("0001", 1);
    const auto counts = test::sweep(path, good, [&](const std::string&) {
      return same_image(std::string(kind) == "rgb" ? cache.rgb("0001", 1) : cache.flow("0001", 1), reference);
    }, true, true, 61);
    EXPECT_EQ(counts.errors, counts.variants) << kind;
    atomic_write(path, good);
  }
  const std::string lanes = cache_dir + "/0001/lanes.json";
  const std::string good = read_file(lanes);
  const auto reference = cache.lanes("0001", 3).points;
  const auto counts = test::sweep(lanes, good, [&](const std::string&) {
    return prep::PreparedCache::open(cache_dir).lanes("0001", 3).points == reference;
  }, true, true, 31);
  EXPECT_EQ(counts.errors, counts.variants);
  atomic_write(lanes, good);
  EXPECT_TRUE(prep::check_cache(cache_dir).empty());
}

// The message says what to do.
TEST(CorruptFile, PreparedCacheEntryWithAFlippedByteSaysTheHashDiffers) {
  test::TempDir dir;
  const std::string cache_dir = prepare_small_cache(dir);
  const prep::PreparedCache cache = prep::PreparedCache::open(cache_dir);
  const std::string path = cache.path("0001", "flow", 2);
  std::string bytes = read_file(path);
  bytes[bytes.size() / 2] ^= 0x10;
  atomic_write(path, bytes);
  try {
    cache.flow("0001", 2);
    FAIL() << "a corrupt cache entry was read";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find("differs from the manifest"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("toi prepare"), std::string::npos) << e.what();
  }
}

// A real checkpoint's container (fuzz/seeds/checkpoint/tiny.ckpt, written by save_checkpoint;
// CheckpointSeeds.* in test_reliability_torch keeps it loadable): through the fuzz target's
// check, every truncation and flip is an error naming the input or the same records.
TEST(CorruptFile, CheckpointContainerTruncatedOrBitFlippedIsAnErrorOrTheSameRecords) {
  const std::string seed = std::string(TOI_SOURCE_DIR) + "/fuzz/seeds/checkpoint/tiny.ckpt";
  const std::string good = read_file(seed);
  const model::CheckpointHeader reference = model::read_checkpoint_header(good, seed);
  test::TempDir dir;
  const std::string path = dir / "checkpoint.pt";
  const auto counts = test::sweep(path, good, [&](const std::string& p) {
    const std::string bytes = read_file(p);
    fuzz::check_checkpoint(bytes);  // throws fuzz::Finding (not a toi::Error) on a broken invariant
    const model::CheckpointHeader h = model::read_checkpoint_header(bytes, p);
    return h.version == reference.version && h.config_yaml == reference.config_yaml &&
           h.training_state == reference.training_state && h.model_bytes == reference.model_bytes;
  }, true, false, 1);  // every byte of the (small) file
  EXPECT_GT(counts.errors, counts.variants * 3 / 4);
}

// The zip index names the entry whose CRC-32 differs.
TEST(CorruptFile, ZipEntryWithAFlippedByteNamesTheEntry) {
  const std::string seed = std::string(TOI_SOURCE_DIR) + "/fuzz/seeds/checkpoint/tiny.ckpt";
  std::string bytes = read_file(seed);
  const auto entries = read_zip_index(bytes, seed);
  const ZipEntry* config = nullptr;
  for (const auto& e : entries)
    if (e.name.size() > 11 && e.name.compare(e.name.size() - 11, 11, "config.yaml") == 0) config = &e;
  ASSERT_NE(config, nullptr);
  ASSERT_GT(config->size, 0u);
  bytes[config->data_offset] ^= 0x01;
  try {
    read_zip_index(bytes, "ckpt.pt");
    FAIL() << "a flipped byte passed the CRC-32 check";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("CRC-32 mismatch in entry '" + config->name + "'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(crc32("123456789"), 0xcbf43926u);  // the standard check value
}

}  // namespace
}  // namespace toi
