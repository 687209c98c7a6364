// Regression tests of every input the fuzz targets (fuzz/) found, minimised by hand, run through
// the same checks (fuzz/checks.h) plus the exact error each must now give.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "config/experiment.h"
#include "core/error.h"
#include "data/parsers.h"
#include "fuzz/checks.h"

namespace toi {
namespace {

// The message of the toi::Error `fn` throws ("" when it throws none).
template <class F>
std::string error_of(F&& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// The checks themselves must be able to fail, or the fuzz targets prove nothing.
TEST(FuzzChecks, FlagOtherExceptionTypesAndErrorsWithoutTheFileName) {
  EXPECT_THROW(fuzz::rows_or_error([] { throw std::out_of_range("stoi"); }), fuzz::Finding);
  EXPECT_THROW(fuzz::rows_or_error([] { throw 42; }), fuzz::Finding);
  EXPECT_THROW(fuzz::rows_or_error([] { throw Error("other.txt", 3, "bad"); }), fuzz::Finding);
  EXPECT_NO_THROW(fuzz::rows_or_error([] { throw Error(fuzz::kOrigin, 3, "bad"); }));
  EXPECT_THROW(fuzz::check(false, "always"), fuzz::Finding);
}

TEST(FuzzChecks, AcceptValidRowsAndStrictErrors) {
  EXPECT_NO_THROW(fuzz::check_toi("0 1 10 20 30 40 1\n"));
  EXPECT_NO_THROW(fuzz::check_toi("0 1 10 20 30 40 7\n"));  // a toi::Error, not a finding
  EXPECT_NO_THROW(fuzz::check_culane("1 2 3 4\n"));
  EXPECT_NO_THROW(fuzz::check_config("data: {clip_length: 4}\n"));
}

// The readers of the inputs people have (MOT boxes, KITTI calibration, yaw CSV, detections) and the rule side
// file of the synthetic world: every truncation
// and every single-byte change of the hand-written seeds (fuzz/seeds) is rows or a toi::Error
// naming the input, under the same checks as the fuzz targets.
TEST(FuzzChecks, MotCalibrationYawCsvRuleLabelsAndDetectionsSurviveTruncationsAndByteFlips) {
  const std::vector<std::pair<void (*)(std::string_view), std::string>> seeds = {
      {fuzz::check_mot, "1,1,912.0,484.0,97.0,109.0,0,7,1\n1,2,1338,418,167,379,1,1,1\n2, 1, 9e2, 4, 9, 1e1, 0.5\n"},
      {fuzz::check_calibration,
       "S_rect_02: 1.242000e+03 3.750000e+02\nP_rect_02: 7.215377e+02 0 6.095593e+02 4.48e+01 0 7.215377e+02 "
       "1.728540e+02 2.16e-01 0 0 1 2.7e-03\n"},
      {fuzz::check_yaw_csv, "frame,yaw_rate_deg_s\n0,0.12\n1,-0.5\n2 3.25\n"},
      {fuzz::check_detections, "1,-1,477.4,133.5,60.9,206.6,0.98,-1,-1,-1\n2,-1,417,152,87,188,0.5\n"},
      {fuzz::check_detections, "0 -1 Car 0 0 -10 100 120 180 200 -1 -1 -1 -1000 -1000 -1000 -10 0.87\n"},
      {fuzz::check_rule_labels,
       "# frame obj_id label rule noise_flipped straight no_solid sidewalk\n0 3 1 traffic_rule 0 1 0 1\n"
       "0 7 0 none 1 0 0 0\n1 3 1 intention 0 0 1 1\n"},
  };
  const char kBytes[] = "\0\n,- .e9x";  // the NUL inside counts, the terminating one does not
  const std::string bytes(kBytes, sizeof kBytes - 1);
  for (const auto& [check, seed] : seeds) {
    for (size_t n = 0; n <= seed.size(); ++n) ASSERT_NO_THROW(check(seed.substr(0, n))) << seed.substr(0, n);
    for (size_t i = 0; i < seed.size(); ++i)
      for (char c : bytes) {
        std::string mutated = seed;
        mutated[i] = c;
        ASSERT_NO_THROW(check(mutated)) << mutated;
      }
  }
}

// fuzz_config, 2026-12-13: a YAML mapping used as a key escaped as YAML::TypedBadConversion.
TEST(FuzzRegression, ConfigKeyThatIsAMappingIsAnError) {
  const char* kInput = "{data: {degenerate: skip}, {}: {}}";
  EXPECT_NO_THROW(fuzz::check_config(kInput));
  ExperimentConfig config;
  std::string message = error_of([&] { apply_yaml(config, kInput, "in.yaml"); });
  EXPECT_NE(message.find("in.yaml:1"), std::string::npos) << message;
  EXPECT_NE(message.find("expected a key name in the config, got a mapping"), std::string::npos) << message;
  EXPECT_NE(error_of([&] { apply_yaml(config, "model:\n  [a, b]: 1\n", "in.yaml"); })
                .find("expected a key name in model, got a list"),
            std::string::npos);
}

// fuzz_config, 2026-12-13: a string with a newline ("a\nb") was written back raw inside double
// quotes, which YAML folds to "a b": the resolved config did not reproduce the run's.
TEST(FuzzRegression, ConfigStringWithControlBytesRoundTrips) {
  EXPECT_NO_THROW(fuzz::check_config("name: \"a\\nb\\tc\\x01d\"\n"));
  ExperimentConfig config, again;
  apply_yaml(config, "name: \"a\\nb\"\n", "in.yaml");
  ASSERT_EQ(config.name, "a\nb");
  apply_yaml(again, to_yaml(config), "resolved.yaml");
  EXPECT_EQ(again.name, "a\nb");
}

// fuzz_ohnbar and fuzz_culane, 2026-12-13: a coordinate beyond float range (1.8e72) came back
// as +inf (silent garbage) instead of an error.
TEST(FuzzRegression, CoordinateBeyondFloatRangeIsAnError) {
  EXPECT_NO_THROW(fuzz::check_ohnbar("150 14 3.472867e+02 1.846024e+72 7.95e+01 5.34e+01 3\n"));
  EXPECT_NO_THROW(fuzz::check_culane("620 590 46080 530E70 500 17\n"));
  EXPECT_NO_THROW(fuzz::check_toi("0 1 -1e39 0 10 10 0\n"));
  std::string message = error_of([] { data::parse_culane_lines("620 590 46080 530E70\n", "a.lines.txt"); });
  EXPECT_NE(message.find("a.lines.txt:1"), std::string::npos) << message;
  EXPECT_NE(message.find("float range for y"), std::string::npos) << message;
  // The largest float itself is still a (valid, if absurd) number.
  EXPECT_EQ(data::parse_culane_lines("3.4028234e38 0 1 1\n", "a").at(0).points[0].first, 3.4028234e38f);
}

// Found reading parse_kitti_tracking next to the fuzz findings: integer columns were cast from
// long to int, so 4294967296 silently became 0 and passed the range checks.
TEST(FuzzRegression, TrackingIntegersBeyondIntRangeAreErrors) {
  const std::string tail = " Car 0 0 -1.5 10 20 30 40 1.5 1.6 3.9 1 2 3 0.1\n";  // 15 columns
  EXPECT_EQ(data::parse_kitti_tracking("0 7" + tail, "t.txt").at(0).track_id, 7);
  std::string message = error_of([&] { data::parse_kitti_tracking("0 4294967303" + tail, "t.txt"); });
  EXPECT_NE(message.find("t.txt:1: expected track_id in"), std::string::npos) << message;
  message = error_of([] {
    data::parse_kitti_tracking("0 1 Car 4294967296 0 -1.5 10 20 30 40 1.5 1.6 3.9 1 2 3 0.1\n", "t.txt");
  });
  EXPECT_NE(message.find("expected truncated in"), std::string::npos) << message;
  EXPECT_NO_THROW(fuzz::check_kitti_tracking("0 1 Car 0 4294967296 -1 10 20 30 40 1 1 1 1 2 3 0\n"));
}

}  // namespace
}  // namespace toi
