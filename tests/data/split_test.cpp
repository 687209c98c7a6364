// Splits: determinism, fractions, no drive in both sets, the file round trip and its errors.
#include "data/split.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/text.h"
#include "data/dataset.h"
#include "test_util.h"

namespace toi::data {
namespace {

// `n_drives` drives "0000".."00NN", drive i annotated at frames 0, 2, 4, ... (frames_each).
std::vector<Drive> drives_with(int n_drives, int frames_each) {
  std::vector<Drive> drives;
  for (int i = 0; i < n_drives; ++i) {
    Drive d;
    char id[8];
    std::snprintf(id, sizeof id, "%04d", i);
    d.id = id;
    for (int f = 0; f < frames_each; ++f) d.rows.push_back(AnnotationRow{2 * f, 1, Box{0, 0, 9, 9}, 0});
    d.num_frames = 2 * frames_each;
    drives.push_back(d);
  }
  return drives;
}

size_t total(const Split& s) { return s.train.size() + s.test.size(); }

TEST(Splitmix64, MatchesTheReferenceSequence) {
  uint64_t state = 0;
  EXPECT_EQ(splitmix64_next(state), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(splitmix64_next(state), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(splitmix64_next(state), 0x06c45d188009454fULL);
}

TEST(MakeSplit, FrameSplitHasThePaperFractionAndIsDeterministic) {
  // 9,858 annotated frames, as the paper's TOI: 31 drives x 318 frames.
  auto drives = drives_with(31, 318);
  DataConfig c;
  ASSERT_EQ(c.split, "frames");
  Split a = make_split(drives, c);
  EXPECT_EQ(total(a), 9858u);
  EXPECT_EQ(a.train.size(), 8123u);  // round(0.824 * 9858) = round(8122.99)
  EXPECT_EQ(a.test.size(), 1735u);   // the paper: 8,121 : 1,737

  Split b = make_split(drives, c);
  EXPECT_EQ(a.train, b.train);
  EXPECT_EQ(a.test, b.test);
  EXPECT_TRUE(std::is_sorted(a.train.begin(), a.train.end()));
  EXPECT_TRUE(std::is_sorted(a.test.begin(), a.test.end()));

  std::set<ClipKey> train(a.train.begin(), a.train.end());
  for (const auto& k : a.test) EXPECT_EQ(train.count(k), 0u);
  EXPECT_EQ(train.size() + a.test.size(), 9858u);

  c.split_seed = 1;
  Split other = make_split(drives, c);
  EXPECT_EQ(other.train.size(), 8123u);
  EXPECT_NE(other.test, a.test);
  // A random frame split mixes drives: most drives have test frames.
  std::set<std::string> test_drives;
  for (const auto& k : a.test) test_drives.insert(k.first);
  EXPECT_GT(test_drives.size(), 25u);
}

TEST(MakeSplit, FrameSplitIsFixedForSeedZero) {
  // The exact result of seed 0 on 10 frames: guards against an accidental change of the PRNG
  // or the shuffle (results must not depend on the standard library).
  auto drives = drives_with(1, 10);
  DataConfig c;
  c.train_fraction = 0.7;
  Split s = make_split(drives, c);
  ASSERT_EQ(s.test.size(), 3u);
  std::vector<int> test_frames;
  for (const auto& k : s.test) test_frames.push_back(k.second);
  // Computed outside this code base (a few lines of Python with the reference splitmix64 and
  // the same Fisher-Yates): shuffled order 12 6 4 18 16 2 8 | 14 0 10 -> test {0, 10, 14}.
  EXPECT_EQ(test_frames, (std::vector<int>{0, 10, 14}));
}

TEST(MakeSplit, DriveSplitKeepsEachDriveOnOneSide) {
  auto drives = drives_with(14, 20);
  DataConfig c;
  c.split = "drives";
  Split s = make_split(drives, c);
  EXPECT_EQ(total(s), 280u);
  std::set<std::string> train, test;
  for (const auto& k : s.train) train.insert(k.first);
  for (const auto& k : s.test) test.insert(k.first);
  EXPECT_EQ(train.size(), 12u);  // round(0.824 * 14) = 12 drives
  EXPECT_EQ(test.size(), 2u);
  for (const auto& id : test) EXPECT_EQ(train.count(id), 0u) << id;
  Split again = make_split(drives, c);
  EXPECT_EQ(again.test, s.test);

  c.test_drives = {"0003", "0007"};
  Split fixed = make_split(drives, c);
  test.clear();
  for (const auto& k : fixed.test) test.insert(k.first);
  EXPECT_EQ(test, (std::set<std::string>{"0003", "0007"}));
  EXPECT_EQ(fixed.test.size(), 40u);
  for (const auto& k : fixed.train) EXPECT_TRUE(k.first != "0003" && k.first != "0007");

  c.test_drives = {"9999"};
  EXPECT_THROW(make_split(drives, c), Error);
  c.test_drives.clear();
  c.train_fraction = 0.99;  // still leaves one drive for test
  make_split(drives, c);
  std::set<std::string> t2;
  for (const auto& k : make_split(drives, c).test) t2.insert(k.first);
  EXPECT_EQ(t2.size(), 1u);
  EXPECT_THROW(make_split(drives_with(1, 5), c), Error);
}

// Drives of data.sources (train_only) are never split: every frame of theirs is train, and the
// scored drives split exactly as without them.
TEST(MakeSplit, TrainOnlyDrivesAreAlwaysTrain) {
  auto drives = drives_with(6, 10);
  auto extra = drives_with(2, 5);
  for (auto& d : extra) d.id = "ohnbar-" + d.id, d.source = "ohnbar-";
  auto all = drives;
  all.insert(all.end(), extra.begin(), extra.end());
  for (const std::string kind : {"frames", "drives"}) {
    DataConfig c;
    c.split = kind;
    const Split alone = make_split(drives, c), with = make_split(all, c);
    EXPECT_EQ(with.test, alone.test) << kind;
    EXPECT_EQ(with.train.size(), alone.train.size() + 10) << kind;
    for (const auto& k : with.test) EXPECT_EQ(k.first.rfind("ohnbar-", 0), std::string::npos);
  }
  DataConfig c;
  c.split = "drives";
  c.test_drives = {"ohnbar-0000"};
  EXPECT_THROW(make_split(all, c), Error);
}

TEST(MakeSplit, RefusesBadConfig) {
  auto drives = drives_with(3, 5);
  DataConfig c;
  c.train_fraction = 1.0;
  EXPECT_THROW(make_split(drives, c), Error);
  c.train_fraction = 0.0;
  EXPECT_THROW(make_split(drives, c), Error);
  c.train_fraction = 0.5;
  c.split = "scenes";
  EXPECT_THROW(make_split(drives, c), Error);
}

TEST(SplitFile, RoundTripsAndResolves) {
  test::TempDir dir;
  auto drives = drives_with(4, 6);
  DataConfig c;
  Split s = make_split(drives, c);
  write_split(s, dir / "split.txt", "split=frames seed=0\ntrain_fraction=0.824");
  const std::string text = read_file(dir / "split.txt");
  EXPECT_EQ(text.rfind("# toi split", 0), 0u);
  EXPECT_NE(text.find("# train_fraction=0.824\n"), std::string::npos);
  EXPECT_NE(text.find("\ntrain 0000 "), std::string::npos);
  Split back = read_split(dir / "split.txt");
  EXPECT_EQ(back.train, s.train);
  EXPECT_EQ(back.test, s.test);

  c.split_file = dir / "split.txt";
  c.split_seed = 5;  // ignored: the file wins
  Split resolved = resolve_split(drives, c);
  EXPECT_EQ(resolved.test, s.test);
  // A key that is not an annotated frame of the drives is refused, naming its line.
  std::ofstream(dir / "bad.txt") << "# x\ntrain 0000 0\ntest 0000 1\n";
  c.split_file = dir / "bad.txt";
  try {
    resolve_split(drives, c);
    FAIL() << "expected toi::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.line(), 3);
  }
}

TEST(SplitFile, RefusesMalformedLines) {
  test::TempDir dir;
  auto expect_line = [&](const std::string& text, long line, const std::string& needle) {
    std::ofstream(dir / "s.txt") << text;
    try {
      read_split(dir / "s.txt");
      ADD_FAILURE() << "expected toi::Error for: " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), dir / "s.txt");
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_line("# h\ntrain 0001 3\nvalid 0001 4\n", 3, "'train' or 'test'");
  expect_line("train 0001\n", 1, "expected 3 columns");
  expect_line("train 0001 3 4\n", 1, "expected 3 columns");
  expect_line("train 0001 x\n", 1, "frame");
  expect_line("train 0001 -2\n", 1, "non-negative");
  expect_line("train 0001 2\n\ntest 0001 2\n", 3, "already listed on line 1");
  EXPECT_THROW(read_split(dir / "none.txt"), Error);
  std::ofstream(dir / "empty.txt") << "# only a header\n";
  EXPECT_EQ(total(read_split(dir / "empty.txt")), 0u);
}

}  // namespace
}  // namespace toi::data
