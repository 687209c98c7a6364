// `toi prepare` end to end on tiny drives: what is prepared, re-runs, staleness, a run killed
// with SIGKILL and resumed, and the PreparedCache reader.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <spawn.h>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "prep/cache.h"
#include "prep/prepare.h"
#include "prep_fixture.h"
#include "test_util.h"

extern char** environ;

namespace toi::prep {
namespace {

namespace fs = std::filesystem;

// Drive 0001: 8 frames annotated at 3 and 7; drive 0002: 5 frames annotated at 4.
// With T = 3: 0001 needs frames 1..3 and 5..7, 0002 needs 2..4.
struct Dataset {
  std::string root;
  explicit Dataset(const std::string& r) : root(r) {
    test::write_drive(root, "0001", 8, 64, 40, {3, 7}, 1);
    test::write_drive(root, "0002", 5, 64, 40, {4}, 2);
    test::write_labels(root + "/labels", "0001", {3, 7}, 64, 40);
    test::write_labels(root + "/labels", "0002", {4}, 64, 40);
    test::write_culane(root + "/lanes", "0001", {1, 2, 3, 5, 6, 7}, 64, 40);
    test::write_culane(root + "/lanes", "0002", {2, 3, 4}, 64, 40);
  }
  PrepareRequest request(const std::string& out) const {
    return {root + "/raw", root + "/annotations", out};
  }
};

PrepConfig small_config(const std::string& root) {
  PrepConfig config;
  config.input_size = 48;
  config.semantic = "png:" + root + "/labels";
  config.lanes = "detect";
  config.threads = 2;
  return config;
}

data::DataConfig clips_of(int t) {
  data::DataConfig d;
  d.clip_length = t;
  return d;
}

PrepareHooks quiet() {
  PrepareHooks h;
  h.progress = false;
  h.manifest_flush_every = 3;
  return h;
}

// Every file of a cache (but the manifest and config) -> its content hash.
std::map<std::string, std::string> hashes(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string();
    if (rel == "manifest.json") continue;
    out[rel] = fnv1a_hex(read_file(e.path().string()));
  }
  return out;
}

TEST(Prepare, PreparesOnlyTheFramesClipsNeed) {
  test::TempDir dir;
  Dataset data(dir.str());
  const auto s = prepare(data.request(dir / "cache"), small_config(data.root), clips_of(3), quiet());
  EXPECT_EQ(s.frames, 9);
  // 9 rgb + 9 flow + 3 semantic + 2 lanes.json
  EXPECT_EQ(s.computed, 23);
  EXPECT_EQ(s.skipped, 0);
  const auto cache = PreparedCache::open(dir / "cache");
  EXPECT_EQ(cache.drives(), (std::vector<std::string>{"0001", "0002"}));
  EXPECT_EQ(cache.frames("0001"), (std::vector<int>{1, 2, 3, 5, 6, 7}));
  EXPECT_FALSE(cache.has_frame("0001", 0));
  EXPECT_FALSE(cache.has_frame("0001", 4));
  EXPECT_FALSE(file_exists(cache.path("0001", "rgb", 4)));
  EXPECT_FALSE(file_exists(cache.path("0001", "semantic", 2)));  // annotated frames only
  EXPECT_TRUE(check_cache(dir / "cache").empty());
  EXPECT_EQ(cache.info().flow_method, "dis");
  EXPECT_EQ(cache.info().input_size, 48);
}

TEST(Prepare, CacheReaderReturnsRgbImagesAndLanes) {
  test::TempDir dir;
  Dataset data(dir.str());
  PrepConfig config = small_config(data.root);
  config.lanes = "culane:" + data.root + "/lanes";
  prepare(data.request(dir / "cache"), config, clips_of(3), quiet());
  const auto cache = PreparedCache::open(dir / "cache");
  const cv::Mat rgb = cache.rgb("0001", 3);
  EXPECT_EQ(rgb.size(), cv::Size(48, 48));
  EXPECT_EQ(rgb.type(), CV_8UC3);
  const cv::Mat flow = cache.flow("0001", 3);
  EXPECT_EQ(flow.size(), cv::Size(48, 48));
  EXPECT_GT(cv::mean(flow)[0] + cv::mean(flow)[1] + cv::mean(flow)[2], 1.0);  // frames move
  const cv::Mat sem = cache.semantic("0001", 7);
  ASSERT_EQ(sem.size(), cv::Size(48, 48));
  EXPECT_EQ(sem.at<cv::Vec3b>(47, 0), cv::Vec3b(128, 64, 128));  // road, in RGB order
  EXPECT_EQ(sem.at<cv::Vec3b>(0, 0), cv::Vec3b(70, 130, 180));   // sky
  const FrameLanes& lanes = cache.lanes("0002", 4);
  EXPECT_EQ(lanes.num_lanes(), 2);
  EXPECT_NEAR(lanes.points[0], 0.25f, 0.02f);
  EXPECT_EQ(lanes.polylines.size(), 2u);
  EXPECT_THROW(cache.rgb("0001", 4), Error);
  EXPECT_THROW(cache.semantic("0001", 2), Error);
  EXPECT_THROW(cache.lanes("0009", 1), Error);
}

TEST(Prepare, FrameZeroHasZeroFlow) {
  test::TempDir dir;
  Dataset data(dir.str());
  prepare(data.request(dir / "cache"), small_config(data.root), clips_of(4), quiet());
  const auto cache = PreparedCache::open(dir / "cache");
  ASSERT_TRUE(cache.has_frame("0001", 0));
  EXPECT_EQ(cv::countNonZero(cache.flow("0001", 0).reshape(1)), 0);
}

TEST(Prepare, ReRunSkipsValidEntriesAndRedoesStaleOnes) {
  test::TempDir dir;
  Dataset data(dir.str());
  const std::string out = dir / "cache";
  PrepConfig config = small_config(data.root);
  prepare(data.request(out), config, clips_of(3), quiet());
  const auto first = hashes(out);
  auto s = prepare(data.request(out), config, clips_of(3), quiet());
  EXPECT_EQ(s.computed, 0);
  EXPECT_EQ(s.skipped, 23);

  // A damaged file and a deleted one: --check lists both, a re-run redoes exactly them.
  atomic_write(out + "/0001/flow/0000000002.png", "damaged");
  fs::remove(out + "/0002/rgb/0000000003.png");
  const auto problems = check_cache(out);
  ASSERT_EQ(problems.size(), 2u);
  std::set<std::string> paths{problems[0].path, problems[1].path};
  EXPECT_TRUE(paths.count("0001/flow/0000000002.png"));
  EXPECT_TRUE(paths.count("0002/rgb/0000000003.png"));
  s = prepare(data.request(out), config, clips_of(3), quiet());
  EXPECT_EQ(s.computed, 2);
  EXPECT_EQ(hashes(out), first);

  // Another flow method: only the flow images (and nothing else) are recomputed.
  config.flow.method = "farneback";
  s = prepare(data.request(out), config, clips_of(3), quiet());
  EXPECT_EQ(s.computed, 9);
  EXPECT_TRUE(check_cache(out).empty());

  // A changed source image makes its entries stale.
  cv::imwrite(data.root + "/raw/2011_09_26/2011_09_26_drive_0002_sync/image_02/data/0000000004.png",
              test::textured_image(64, 40, 99));
  bool stale = false;
  for (const auto& p : check_cache(out))
    stale = stale || (p.path == "0002/rgb/0000000004.png" && p.problem.find("source") != std::string::npos);
  EXPECT_TRUE(stale);
  s = prepare(data.request(out), config, clips_of(3), quiet());
  // rgb 4, flow 4 and the detected lanes of 0002; semantic 4 comes from the label PNG only.
  EXPECT_EQ(s.computed, 3);
}

// The child half of the kill test: prepares, and SIGKILLs itself after K finished tasks.
TEST(PrepareChild, DISABLED_KilledMidRun) {
  const char* root = std::getenv("TOI_PREP_CHILD_ROOT");
  const char* kill_after = std::getenv("TOI_PREP_CHILD_KILL_AFTER");
  if (!root || !kill_after) GTEST_SKIP() << "only run by Prepare.KilledRunResumesToTheSameCache";
  PrepareHooks hooks = quiet();
  const int k = std::atoi(kill_after);
  hooks.on_task_done = [k](int64_t done) {
    if (done >= k) std::raise(SIGKILL);
  };
  Dataset data(root);  // rewrites the same bytes
  prepare(data.request(std::string(root) + "/killed"), small_config(root), clips_of(3), hooks);
}

TEST(Prepare, KilledRunResumesToTheSameCache) {
  test::TempDir dir;
  Dataset data(dir.str());
  prepare(data.request(dir / "whole"), small_config(data.root), clips_of(3), quiet());

  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string root_env = "TOI_PREP_CHILD_ROOT=" + data.root;
  const std::string kill_env = "TOI_PREP_CHILD_KILL_AFTER=7";
  std::vector<std::string> env_strings{root_env, kill_env};
  for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string a0 = self, a1 = "--gtest_filter=PrepareChild.DISABLED_KilledMidRun",
              a2 = "--gtest_also_run_disabled_tests";
  char* argv[] = {a0.data(), a1.data(), a2.data(), nullptr};
  pid_t pid;
  ASSERT_EQ(posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv, envp.data()), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child was not killed";

  const std::string killed = dir / "killed";
  ASSERT_TRUE(file_exists(killed + "/manifest.json"));  // flushed every 3 tasks
  EXPECT_FALSE(check_cache(killed).empty());            // incomplete, and says so
  const auto s = prepare(data.request(killed), small_config(data.root), clips_of(3), quiet());
  EXPECT_GT(s.skipped, 0);
  EXPECT_LT(s.computed, 23);
  EXPECT_TRUE(check_cache(killed).empty());
  auto whole = hashes(dir / "whole"), resumed = hashes(killed);
  EXPECT_EQ(resumed, whole);
}

TEST(Prepare, SemanticNoneIsRecordedAndNeverASilentZero) {
  test::TempDir dir;
  Dataset data(dir.str());
  PrepConfig config = small_config(data.root);
  config.semantic = "none";
  prepare(data.request(dir / "cache"), config, clips_of(3), quiet());
  const auto cache = PreparedCache::open(dir / "cache");
  EXPECT_FALSE(cache.has_semantic());
  EXPECT_EQ(cache.info().semantic_source, "none");
  try {
    cache.semantic("0001", 3);
    FAIL() << "semantic map returned for a --semantic none cache";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none"), std::string::npos);
  }
}

TEST(Prepare, BadImportsAreClearErrorsNamingTheFile) {
  test::TempDir dir;
  Dataset data(dir.str());
  auto expect_error = [&](PrepConfig config, const std::string& needle) {
    try {
      prepare(data.request(dir / "cache"), config, clips_of(3), quiet());
      ADD_FAILURE() << "accepted; expected an error naming " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  // Unknown class id in a label map.
  cv::Mat bad(40, 64, CV_8UC1, cv::Scalar(0));
  bad.at<uchar>(5, 5) = 42;
  cv::imwrite(data.root + "/labels/0002/0000000004.png", bad);
  expect_error(small_config(data.root), "0002/0000000004.png");
  // Wrong size with semantic_size_mismatch = error.
  cv::imwrite(data.root + "/labels/0002/0000000004.png", cv::Mat(20, 32, CV_8UC1, cv::Scalar(0)));
  PrepConfig strict = small_config(data.root);
  strict.semantic_size_mismatch = "error";
  expect_error(strict, "32x20");
  // ... and resized (a documented warning) by default.
  EXPECT_NO_THROW(prepare(data.request(dir / "cache"), small_config(data.root), clips_of(3), quiet()));
  // A missing label map.
  fs::remove(data.root + "/labels/0002/0000000004.png");
  expect_error(small_config(data.root), "0000000004.png");
  test::write_labels(data.root + "/labels", "0002", {4}, 64, 40);

  // Lanes: a lane with one point; a missing frame (error, or no lanes with missing=empty).
  PrepConfig lanes = small_config(data.root);
  lanes.lanes = "culane:" + data.root + "/lanes";
  atomic_write(data.root + "/lanes/0002/0000000003.lines.txt", "12.0 39.0\n");
  expect_error(lanes, "0000000003.lines.txt");
  fs::remove(data.root + "/lanes/0002/0000000003.lines.txt");
  expect_error(lanes, "0000000003.lines.txt");
  lanes.lane.missing = "empty";
  prepare(data.request(dir / "cache"), lanes, clips_of(3), quiet());
  const auto cache = PreparedCache::open(dir / "cache");
  EXPECT_EQ(cache.lanes("0002", 3).num_lanes(), 0);
  EXPECT_EQ(cache.lanes("0002", 4).num_lanes(), 2);
  EXPECT_TRUE(check_cache(dir / "cache").empty());
}

TEST(Prepare, MissingImageOfANeededFrameIsAnError) {
  test::TempDir dir;
  Dataset data(dir.str());
  fs::remove(data.root + "/raw/2011_09_26/2011_09_26_drive_0001_sync/image_02/data/0000000001.png");
  EXPECT_THROW(prepare(data.request(dir / "cache"), small_config(data.root), clips_of(3), quiet()), Error);
}

TEST(PreparedCache, OpenRefusesAFolderWithoutManifest) {
  test::TempDir dir;
  EXPECT_THROW(PreparedCache::open(dir.str()), Error);
  atomic_write(dir / "manifest.json", "{ not json");
  EXPECT_THROW(PreparedCache::open(dir.str()), Error);
}

}  // namespace
}  // namespace toi::prep
