// `toi prepare` on a full disk (a 64 KiB tmpfs; GTEST_SKIP where mounting is not permitted): the
// error names the path and says the disk is full, no temporary is left, every file the manifest
// records is whole, and the next run with space resumes (keeps what was done) and ends with the
// same cache as a run that never ran out of space. (train and predict: full_disk_train_predict_
// test.cpp in test_reliability_torch.)
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "fault_util.h"
#include "prep/cache.h"
#include "prep/prep_fixture.h"
#include "prep/prepare.h"
#include "test_util.h"

namespace toi {
namespace {

struct PrepareSetup {
  prep::PrepConfig prep;
  data::DataConfig data;
  prep::PrepareHooks hooks;
  PrepareSetup() {
    prep.input_size = 32;
    prep.threads = 1;
    data.clip_length = 4;
    hooks.progress = false;
    hooks.manifest_flush_every = 5;
  }
  prep::PrepareSummary run(const test::TempDir& src, const std::string& out) const {
    return prep::prepare({src / "raw", src / "annotations", out}, prep, data, hooks);
  }
};

bool starts_with(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

TEST(FaultFullDisk, PrepareOnAFullDiskNamesThePathKeepsWhatIsWholeAndTheNextRunCompletes) {
  test::TempDir src;
  test::write_drive(src.str(), "0001", 8, 64, 48, {3, 7}, 1);
  test::write_drive(src.str(), "0002", 8, 64, 48, {5, 7}, 2);
  const PrepareSetup setup;
  const prep::PrepareSummary whole = setup.run(src, src / "reference");

  test::SmallTmpfs disk(64 * 1024);
  if (!disk.ok()) GTEST_SKIP() << disk.reason();
  const std::string cache = disk / "cache";
  std::string message;
  try {
    setup.run(src, cache);
  } catch (const Error& e) {
    message = e.what();
  }
  ASSERT_FALSE(message.empty()) << "the cache fitted in 64 KiB: the test needs a bigger drive";
  EXPECT_NE(message.find(cache + "/"), std::string::npos) << message;
  EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  EXPECT_TRUE(test::leftover_temporaries(cache).empty()) << test::leftover_temporaries(cache).front();
  // Nothing that claims to be whole is not: every entry the manifest records exists with its
  // content hash; what is absent is "never prepared" and the run is marked incomplete.
  ASSERT_TRUE(file_exists(cache + "/manifest.json"));
  int never_prepared = 0;
  for (const auto& p : prep::check_cache(cache)) {
    if (starts_with(p.problem, "not in manifest")) ++never_prepared;
    else EXPECT_TRUE(p.path == "manifest.json" && starts_with(p.problem, "incomplete run")) << p.path << ": " << p.problem;
  }
  EXPECT_GT(never_prepared, 0);

  disk.resize(16 << 20);  // room again: the next run resumes
  const prep::PrepareSummary resumed = setup.run(src, cache);
  EXPECT_GT(resumed.skipped, 0) << "the second run recomputed everything";
  EXPECT_EQ(resumed.skipped + resumed.computed, whole.computed);
  EXPECT_TRUE(prep::check_cache(cache).empty());
  const auto files = test::list_files(cache);
  EXPECT_EQ(files, test::list_files(src / "reference"));
  for (const auto& f : files) {
    if (f == "manifest.json") continue;  // holds the output folder's paths
    EXPECT_EQ(read_file(cache + "/" + f), read_file(src / ("reference/" + f))) << f;
  }
}

}  // namespace
}  // namespace toi
