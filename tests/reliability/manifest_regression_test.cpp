// Regression tests of the prepared-cache reader's fuzz findings (fuzz_manifest), through the same
// check (fuzz/checks_prep.h) plus the exact error each must now give.
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "fuzz/checks_prep.h"
#include "prep/cache.h"
#include "test_util.h"

namespace toi {
namespace {

const char* kRun =
    R"("run": {"annotations_dir": "/a", "flow": {"method": "dis"}, "input_size": 320, "lanes": "detect",)"
    R"( "raw_dir": "/r", "semantic": "none"}, "toi_version": "0.1.0")";

std::string manifest(const std::string& drives, const std::string& run = kRun,
                     const std::string& files = "{}") {
  return R"({"format": "toi-prepared-cache/1", "params": {}, "files": )" + files + R"(, "drives": )" + drives +
         ", " + run + "}";
}

std::string error_of_check(const std::string& input, const std::string& dir, bool open) {
  fuzz::check_manifest(input, dir);  // no Finding: only toi::Error naming the folder
  try {
    if (open) prep::PreparedCache::open(dir);
    else prep::check_cache(dir);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// fuzz_manifest, 2026-12-13: check_cache read entries with nlohmann's at() outside any guard, so
// a manifest without run.semantic escaped as nlohmann::json::out_of_range.
TEST(FuzzRegression, ManifestWithoutAFieldIsAnErrorOfCheckCache) {
  test::TempDir dir;
  std::string run = kRun;
  run.replace(run.find(R"(, "semantic": "none")"), 20, "");
  std::string message = error_of_check(manifest("{}", run), dir.str(), false);
  EXPECT_NE(message.find(dir / "manifest.json"), std::string::npos) << message;
  EXPECT_NE(message.find("malformed manifest"), std::string::npos) << message;
}

// A "format" that is not a string threw nlohmann::json::type_error from value().
TEST(FuzzRegression, ManifestFormatOfAnotherTypeIsAnError) {
  test::TempDir dir;
  std::string message = error_of_check(R"({"format": 5, "run": {}, "drives": {}, "files": {}})", dir.str(), true);
  EXPECT_NE(message.find("not a manifest of format toi-prepared-cache/1"), std::string::npos) << message;
}

// A lanes.json frame key that is not a number threw std::invalid_argument from std::stoi.
TEST(FuzzRegression, LanesFrameKeyThatIsNotANumberIsAnError) {
  test::TempDir dir;
  std::string points = "0";
  for (int i = 1; i < 80; ++i) points += ",0";
  const std::string entry = R"({"points": [)" + points + R"(], "valid": [false, false, false, false], "polylines": []})";
  // The reader checks lanes.json against its manifest hash first (fuzz::check_manifest fills it in).
  const std::string files = R"({"0001/lanes.json": {"hash": ")" + std::string(fuzz::kLanesHashPlaceholder) + R"("}})";
  const std::string input = manifest(R"({"0001": {"frames": [0], "annotated": [0]}})", kRun, files) +
                            std::string(fuzz::kLanesSeparator) + R"({"frames": {"x1": )" + entry + "}}";
  std::string message = error_of_check(input, dir.str(), true);
  EXPECT_NE(message.find(dir / "0001/lanes.json"), std::string::npos) << message;
  EXPECT_NE(message.find("frame key"), std::string::npos) << message;
}

}  // namespace
}  // namespace toi
