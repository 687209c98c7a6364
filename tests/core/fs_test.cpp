#include "core/fs.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "core/text.h"
#include "test_util.h"

namespace toi {

TEST(Fs, AtomicWriteReplacesWholeAndLeavesNoTemporary) {
  test::TempDir dir;
  std::string path = dir / "sub/out.txt";
  atomic_write(path, "first");
  atomic_write(path, "second");
  EXPECT_EQ(read_file(path), "second");
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir / "sub")) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(Fs, AtomicWriteIntoUnwritablePlaceNamesThePath) {
  try {
    atomic_write("/proc/toi_cannot_write_here/x.txt", "x");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/toi_cannot_write_here"), std::string::npos);
  }
}

TEST(Fs, HashIsStableAndSensitive) {
  EXPECT_EQ(fnv1a_hex(""), "cbf29ce484222325");
  EXPECT_NE(fnv1a_hex("a"), fnv1a_hex("b"));
}

}  // namespace toi
