#pragma once
// Helpers shared by the test suites.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace toi::test {

// ../shared/data (or $TOI_SHARED_DATA): the real sample files. Tests named RealData* use it.
inline std::string shared_data_dir() {
  if (const char* env = std::getenv("TOI_SHARED_DATA")) return env;
  return TOI_SHARED_DATA_DIR;
}

// A file of the real data folder: shared_data_dir()/rel.
inline std::string shared(const std::string& rel) { return shared_data_dir() + "/" + rel; }

// Skips the calling test, with a clear message, when the real data folder is absent.
#define TOI_REQUIRE_SHARED_DATA()                                                             \
  do {                                                                                        \
    if (!std::filesystem::is_directory(::toi::test::shared_data_dir()))                       \
      GTEST_SKIP() << "real data folder " << ::toi::test::shared_data_dir()                   \
                   << " does not exist: skipping (it always exists in CI)";                   \
  } while (0)

// Writes `bytes` to `path` (binary), creating its folder.
inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

// A fresh temporary folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    auto base = std::filesystem::temp_directory_path();
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("toi_") + (info ? info->test_suite_name() : "x") + "_" +
                       (info ? info->name() : "y") + "_" + std::to_string(std::rand());
    for (char& c : name)
      if (c == '/') c = '_';
    path_ = base / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace toi::test
