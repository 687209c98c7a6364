// run/state_file: RUN/model.json and RUN/ensemble.json are read and checked by one function;
// each way a file can be wrong is an error naming it, in words that say what the file is.
#include "run/state_file.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "test_util.h"

namespace toi::run {
namespace {

// The message of the toi::Error that reading `path` throws (fails the test when none is thrown).
std::string error_of(const std::string& path, const std::string& noun) {
  try {
    read_state_file(path, "toi-ensemble", 1, noun);
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), path);
    return e.what();
  }
  ADD_FAILURE() << path << ": no error";
  return "";
}

TEST(StateFile, ReadsAFileOfItsFormatAndVersion) {
  test::TempDir tmp;
  const std::string path = tmp / "ensemble.json";
  test::write_bytes(path, R"({"format": "toi-ensemble", "version": 1, "combine": "mean"})");
  EXPECT_EQ(read_state_file(path, "toi-ensemble", 1, "ensemble").at("combine"), "mean");
}

TEST(StateFile, MissingMalformedOrOfAnotherFormatIsAnErrorNamingTheFile) {
  test::TempDir tmp;
  const std::string path = tmp / "ensemble.json";
  EXPECT_NE(error_of(path, "ensemble").find("no ensemble: train the run first"), std::string::npos);
  test::write_bytes(path, "{\"format\": ");
  EXPECT_NE(error_of(path, "ensemble").find("not an ensemble file (expected JSON)"), std::string::npos);
  EXPECT_NE(error_of(path, "baseline model").find("not a baseline model file (expected JSON)"), std::string::npos);
  for (const char* bytes : {R"([1, 2])", R"({"format": "toi-box-model", "version": 1})",
                            R"({"format": "toi-ensemble", "version": 2})"}) {
    test::write_bytes(path, bytes);
    EXPECT_NE(error_of(path, "ensemble").find("expected a toi-ensemble file of version 1"), std::string::npos) << bytes;
  }
}

}  // namespace
}  // namespace toi::run
