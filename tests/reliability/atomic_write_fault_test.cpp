// Faults while writing with toi::atomic_write: SIGKILL mid-write, and a full disk (a tiny tmpfs
// when mounting is permitted, and a file-size limit, which needs no privileges).
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "fault_util.h"
#include "test_util.h"

namespace toi {
namespace {

using test::list_dir;

// True when `names` holds `final_name` and otherwise only temporaries of it (`final_name.tmp.*`).
bool only_target_and_its_temporaries(const std::vector<std::string>& names, const std::string& final_name) {
  bool found = false;
  for (const auto& n : names) {
    if (n == final_name) found = true;
    else if (n.rfind(final_name + ".tmp.", 0) != 0) return false;
  }
  return found;
}

TEST(FaultKill, AtomicWriteKilledMidWriteLeavesThePreviousFileWhole) {
  test::TempDir dir;
  const std::string path = dir / "checkpoint.bin";
  const std::string previous(4096, 'p');
  const size_t kBig = size_t(32) << 20;  // 32 MiB: a write that takes a while
  int incomplete_kills = 0;
  for (int attempt = 0; attempt < 8 && incomplete_kills < 2; ++attempt) {
    atomic_write(path, previous);
    test::KillResult r = test::kill_while_writing(path, kBig, [&] {
      std::string bytes(kBig, 'n');
      atomic_write(path, bytes);
    });
    const std::string now = read_file(path);
    // Whole old or whole new: never a prefix of the new content under the final name.
    EXPECT_TRUE(now == previous || (now.size() == kBig && now.find_first_not_of('n') == std::string::npos))
        << "attempt " << attempt << ": " << now.size() << " bytes under the final name";
    if (r.killed_while_incomplete) {
      ++incomplete_kills;
      EXPECT_EQ(now, previous) << "killed mid-write, yet the final name changed";
    }
    EXPECT_TRUE(only_target_and_its_temporaries(list_dir(dir.str()), "checkpoint.bin"));
  }
  EXPECT_GE(incomplete_kills, 1) << "never managed to kill the writer mid-write";
  // The next run writes over the orphaned temporaries' target normally.
  atomic_write(path, "after");
  EXPECT_EQ(read_file(path), "after");
}

TEST(FaultFullDisk, AtomicWriteOnFullTmpfsNamesThePathAndKeepsThePrevious) {
  test::SmallTmpfs disk(64 * 1024);
  if (!disk.ok()) GTEST_SKIP() << disk.reason();
  const std::string path = disk / "out/manifest.json";
  atomic_write(path, "previous");
  std::string message;
  try {
    atomic_write(path, std::string(256 * 1024, 'x'));
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  EXPECT_EQ(read_file(path), "previous");
  EXPECT_EQ(list_dir(disk / "out"), std::vector<std::string>{"manifest.json"}) << "a temporary was left";
  // Once there is room again, the same write succeeds (a rerun resumes).
  atomic_write(path, std::string(16 * 1024, 'y'));
  EXPECT_EQ(read_file(path).size(), 16u * 1024);
}

TEST(FaultFullDisk, AtomicWriteBeyondTheFileSizeLimitNamesThePathAndKeepsThePrevious) {
  test::TempDir dir;
  const std::string path = dir / "cache/lanes.json";
  atomic_write(path, "previous");
  test::ChildResult r = test::run_with_file_size_limit(64 * 1024, [&](std::string& message) {
    try {
      atomic_write(path, std::string(1 << 20, 'x'));
    } catch (const Error& e) {
      message = e.what();
      return 0;
    }
    return 1;  // no error: the limit did not bite
  });
  ASSERT_TRUE(r.exited) << "child killed by signal " << r.signal;
  EXPECT_EQ(r.exit_code, 0) << r.message;
  EXPECT_NE(r.message.find(path), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("write failed"), std::string::npos) << r.message;
  EXPECT_EQ(read_file(path), "previous");
  EXPECT_EQ(list_dir(dir / "cache"), std::vector<std::string>{"lanes.json"}) << "a temporary was left";
}

}  // namespace
}  // namespace toi
