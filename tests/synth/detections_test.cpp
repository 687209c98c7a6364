// The simulated detector (synth/detections.h): `toi synth` writes one MOT det.txt file per drive
// that parses back; with no misses, false positives or jitter it is exactly the annotated boxes;
// misses, false positives, jitter and scores follow their knobs. The rate checks use bounds that
// a correct detector exceeds with probability below 1e-9 for a random seed (Hoeffding for
// Bernoulli counts, Bernstein for Poisson counts); the seeds are fixed, so they never flake.
#include "synth/detections.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <vector>

#include "core/error.h"
#include "core/text.h"
#include "data/parsers.h"
#include "synth/generate.h"
#include "test_util.h"

namespace toi::synth {
namespace {

namespace fs = std::filesystem;

constexpr double kFailureProbability = 1e-9;
const double kLogTerm = std::log(2.0 / kFailureProbability);  // two-sided

// Hoeffding: the mean of n independent Bernoulli draws is within this of p but with
// probability kFailureProbability.
double bernoulli_tolerance(int64_t n) { return std::sqrt(kLogTerm / (2.0 * double(n))); }

// Bernstein: a Poisson(mean) count is within this of its mean but with probability
// kFailureProbability (solves t^2 = 2 L (mean + t / 3)).
double poisson_tolerance(double mean) {
  const double a = 2.0 * kLogTerm / 3.0;
  return (a + std::sqrt(a * a + 8.0 * kLogTerm * mean)) / 2.0;
}

using BoxKey = std::tuple<float, float, float, float>;
BoxKey key(const data::Box& b) { return {b.x1, b.y1, b.x2, b.y2}; }

// frame -> the annotated objects of a TOI file, as the detector is shown them.
std::map<int, std::vector<VisibleObject>> annotated_frames(const std::string& path) {
  std::map<int, std::vector<VisibleObject>> frames;
  for (const auto& row : data::parse_toi(read_file(path), path))
    frames[row.frame].push_back({row.obj_id, row.box, 1.0});
  return frames;
}

// A detector without misses, false positives or jitter: the knobs a test turns start from it.
DetectionSimConfig exact_detector() {
  DetectionSimConfig c;
  c.miss_rate = 0;
  c.false_positives_per_frame = 0;
  c.jitter = 0;
  return c;
}

SynthConfig small_world(int seed, int drives, int frames) {
  SynthConfig c;
  c.seed = seed;
  c.drives = drives;
  c.frames = frames;
  c.semantic = false;
  c.lanes = false;
  return c;
}

GenerateOptions quiet() {
  GenerateOptions o;
  o.progress = false;
  return o;
}

// Per object and frame of a drive: was it detected? Runs `config` over the drive's annotated
// frames with jitter 0, so a detection is an annotated box, byte for byte.
struct Outcome {
  int frame, obj_id;
  bool detected;
};
std::vector<Outcome> run_over_drive(const std::map<int, std::vector<VisibleObject>>& frames,
                                    const DetectionSimConfig& config, uint64_t seed) {
  DetectorSim detector(config, Camera{}, seed);
  std::vector<Outcome> out;
  for (const auto& [frame, objects] : frames) {
    std::map<BoxKey, int> found, shown;
    for (const auto& d : detector.detect(frame, objects)) ++found[key(d.box)];
    for (const auto& o : objects) ++shown[key(o.box)];
    for (const auto& o : objects)
      if (shown[key(o.box)] == 1) out.push_back({frame, o.obj_id, found.count(key(o.box)) > 0});
  }
  return out;
}

// One small default set shared by the read-back tests and, through its annotations, the rates.
class DetectionSet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    generate(small_world(7, 2, 30), dir_->str(), quiet());
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string annotations(const std::string& id) {
    return dir_->str() + "/annotations/toi/" + id + ".txt";
  }
  static std::string detections(const std::string& id) {
    return dir_->str() + "/detections/" + id + ".txt";
  }
  static test::TempDir* dir_;
};
test::TempDir* DetectionSet::dir_ = nullptr;

TEST_F(DetectionSet, FilesExistPerDriveAndParseBack) {
  const Camera camera;
  for (const std::string id : {"0001", "0002"}) {
    ASSERT_TRUE(fs::exists(detections(id))) << id;
    const auto dets = data::parse_mot_detections(read_file(detections(id)), detections(id));
    const auto rows = data::parse_toi(read_file(annotations(id)), annotations(id));
    ASSERT_FALSE(rows.empty());
    for (const auto& d : dets) {
      EXPECT_GE(d.frame, 0);
      EXPECT_LT(d.frame, 30);
      EXPECT_GE(d.score, 0);
      EXPECT_LE(d.score, 1);
      EXPECT_GE(d.box.x1, 0);
      EXPECT_GE(d.box.y1, 0);
      EXPECT_LE(d.box.x2, camera.width + 0.01);  // left + width, each rounded to 0.01
      EXPECT_LE(d.box.y2, camera.height + 0.01);
    }
    // most annotated boxes have a detection over them: 5 % misses, 3 % jitter
    int covered = 0;
    for (const auto& r : rows) {
      double best = 0;
      for (const auto& d : dets) {
        if (d.frame != r.frame) continue;
        const double iw = std::min(d.box.x2, r.box.x2) - std::max(d.box.x1, r.box.x1);
        const double ih = std::min(d.box.y2, r.box.y2) - std::max(d.box.y1, r.box.y1);
        if (iw <= 0 || ih <= 0) continue;
        const double inter = iw * ih;
        const double uni =
            double(d.box.width()) * d.box.height() + double(r.box.width()) * r.box.height() - inter;
        best = std::max(best, inter / uni);
      }
      covered += best >= 0.7;
    }
    EXPECT_GT(covered, 0.8 * double(rows.size())) << id;
    EXPECT_LE(dets.size(), rows.size() + 30u) << id << ": 30 frames at 0.2 false positives a frame";
  }
  EXPECT_FALSE(fs::exists(detections("0003")));
}

// With miss rate 0.3 (independent misses), the missed fraction of all annotated boxes over the
// drives and 10 detector seeds is 0.3 within the Hoeffding bound.
TEST_F(DetectionSet, MissRateDropsThatFractionOfTheBoxes) {
  DetectionSimConfig config = exact_detector();
  config.miss_rate = 0.3;
  config.miss_persistence = 0;
  int64_t shown = 0, missed = 0;
  for (const std::string id : {"0001", "0002"}) {
    const auto frames = annotated_frames(annotations(id));
    for (uint64_t seed = 0; seed < 10; ++seed)
      for (const auto& o : run_over_drive(frames, config, hash3(seed, 41))) {
        ++shown;
        missed += !o.detected;
      }
  }
  ASSERT_GT(shown, 2000);
  const double tolerance = bernoulli_tolerance(shown);
  EXPECT_NEAR(double(missed) / double(shown), 0.3, tolerance) << shown << " boxes";
  EXPECT_LT(tolerance, 0.05);
}

// With persistence rho an object missed in one frame is missed in the next with probability
// m + rho (1 - m), a detected one with m (1 - rho). Each transition is a fresh Bernoulli draw of
// that probability given the previous state, so the Hoeffding bound holds for each.
TEST_F(DetectionSet, MissesComeInBurstsWithPersistence) {
  DetectionSimConfig config = exact_detector();
  config.miss_rate = 0.3;
  config.miss_persistence = 0.6;
  int64_t from_missed = 0, missed_again = 0, from_detected = 0, missed_after_detected = 0;
  for (const std::string id : {"0001", "0002"}) {
    const auto frames = annotated_frames(annotations(id));
    for (uint64_t seed = 0; seed < 10; ++seed) {
      std::map<std::pair<int, int>, bool> detected;  // (frame, obj_id)
      for (const auto& o : run_over_drive(frames, config, hash3(seed, 43)))
        detected[{o.frame, o.obj_id}] = o.detected;
      for (const auto& [k, now] : detected) {
        const auto prev = detected.find({k.first - 1, k.second});
        if (prev == detected.end()) continue;
        if (prev->second) {
          ++from_detected;
          missed_after_detected += !now;
        } else {
          ++from_missed;
          missed_again += !now;
        }
      }
    }
  }
  ASSERT_GT(from_missed, 500);
  ASSERT_GT(from_detected, 500);
  EXPECT_NEAR(double(missed_again) / double(from_missed), 0.3 + 0.6 * 0.7,
              bernoulli_tolerance(from_missed));
  EXPECT_NEAR(double(missed_after_detected) / double(from_detected), 0.3 * 0.4,
              bernoulli_tolerance(from_detected));
}

// End to end: with no misses, false positives or jitter, each frame's detections are exactly
// its annotated boxes (scores aside).
TEST(SynthDetections, ExactDetectorGivesTheAnnotatedBoxes) {
  test::TempDir dir;
  SynthConfig config = small_world(3, 1, 15);
  config.detections = exact_detector();
  generate(config, dir.str(), quiet());
  const std::string ann = dir.str() + "/annotations/toi/0001.txt",
                    det = dir.str() + "/detections/0001.txt";
  std::map<int, std::multiset<BoxKey>> want, got;
  for (const auto& r : data::parse_toi(read_file(ann), ann)) want[r.frame].insert(key(r.box));
  for (const auto& d : data::parse_mot_detections(read_file(det), det)) {
    got[d.frame].insert(key(d.box));
    EXPECT_GT(d.score, 0.3);
  }
  ASSERT_GE(want.size(), 10u);
  EXPECT_EQ(got, want);
}

// Same seed, same bytes, whether the drives run on two worker threads or one (the detector's
// streams are per drive); another seed offset gives other detections of the same world.
TEST(SynthDetections, SameSeedSameBytesOnAnyThreads) {
  test::TempDir a, b, c;
  SynthConfig config = small_world(9, 2, 8);
  config.threads = 2;
  generate(config, a.str(), quiet());
  config.threads = 1;
  generate(config, b.str(), quiet());
  config.detections.seed_offset = 1;
  config.drives = 1;
  generate(config, c.str(), quiet());
  for (const std::string rel : {"/detections/0001.txt", "/detections/0002.txt"}) {
    ASSERT_TRUE(fs::exists(a.str() + rel)) << rel;
    EXPECT_EQ(read_file(a.str() + rel), read_file(b.str() + rel)) << rel;
  }
  const std::string ann = "/annotations/toi/0001.txt", det = "/detections/0001.txt";
  EXPECT_EQ(read_file(a.str() + ann), read_file(c.str() + ann));
  EXPECT_NE(read_file(a.str() + det), read_file(c.str() + det));
}

TEST(SynthDetections, DisabledWritesNothing) {
  test::TempDir dir;
  SynthConfig config = small_world(3, 1, 3);
  config.detections.enabled = false;
  generate(config, dir.str(), quiet());
  EXPECT_TRUE(fs::exists(dir.str() + "/annotations/toi/0001.txt"));
  EXPECT_FALSE(fs::exists(dir.str() + "/detections"));
}

TEST(SynthDetections, OutOfRangeKnobsAreRefused) {
  check_detection_config(DetectionSimConfig{});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto assign : std::vector<void (*)(DetectionSimConfig&, double)>{
           [](DetectionSimConfig&c, double v) { c.miss_rate = v; },
           [](DetectionSimConfig&c, double v) { c.miss_persistence = v; },
           [](DetectionSimConfig&c, double v) { c.false_positives_per_frame = v * 30; },
           [](DetectionSimConfig&c, double v) { c.jitter = v; },
           [](DetectionSimConfig&c, double v) { c.score_noise = v; }}) {
    for (double bad : {-0.1, 1.5, nan}) {
      DetectionSimConfig c;
      assign(c, bad);
      EXPECT_THROW(check_detection_config(c), Error);
    }
  }
  SynthConfig config = small_world(3, 1, 1);
  config.detections.jitter = 0.7;
  test::TempDir dir;
  EXPECT_THROW(generate(config, dir.str(), quiet()), Error);
}

// Poisson(1.5) false positives a frame over 20,000 empty frames: the total within the Bernstein
// bound, the empty frames e^-1.5 of them; every box on the ground ahead, inside the image, of a
// road user's size, with a low score.
TEST(DetectorSim, FalsePositivesAppearAtTheConfiguredRate) {
  DetectionSimConfig config = exact_detector();
  config.false_positives_per_frame = 1.5;
  const Camera camera;
  DetectorSim detector(config, camera, hash3(5, 47));
  const int frames = 20000;
  int64_t total = 0, empty = 0;
  double score_sum = 0;
  for (int f = 0; f < frames; ++f) {
    const auto dets = detector.detect(f, {});
    total += static_cast<int64_t>(dets.size());
    empty += dets.empty();
    for (const auto& d : dets) {
      ASSERT_EQ(d.frame, f);
      EXPECT_GE(d.box.x1, 0);
      EXPECT_LE(d.box.x2, camera.width);
      EXPECT_GE(d.box.y1, 0);
      EXPECT_LE(d.box.y2, camera.height);
      EXPECT_GT(d.box.y2, camera.cy) << "stands on the ground below the horizon";
      EXPECT_GE(d.box.width(), 1);
      EXPECT_GE(d.box.height(), 15) << "a road user at most 45 m away";
      EXPECT_GE(d.score, 0);
      EXPECT_LE(d.score, 1);
      score_sum += d.score;
    }
  }
  const double mean = 1.5 * frames;
  EXPECT_NEAR(double(total), mean, poisson_tolerance(mean));
  EXPECT_LT(poisson_tolerance(mean), 0.05 * mean);
  EXPECT_NEAR(double(empty) / frames, std::exp(-1.5), bernoulli_tolerance(frames));
  EXPECT_LT(score_sum / double(total), 0.45);
}

// Edge noise: sd = jitter * width on x, jitter * height on y, zero mean. 5,000 frames of one
// 200 x 100 box: the sample sd is within 10 % (10 standard errors) of the target.
TEST(DetectorSim, JitterIsProportionalToTheBoxSize) {
  DetectionSimConfig config = exact_detector();
  config.jitter = 0.05;
  DetectorSim detector(config, Camera{}, hash3(5, 53));
  const data::Box box{500, 100, 700, 200};
  const int n = 5000;
  double sx = 0, sxx = 0, sy = 0, syy = 0;
  for (int f = 0; f < n; ++f) {
    const auto dets = detector.detect(f, {{1, box, 1.0}});
    ASSERT_EQ(dets.size(), 1u);
    const double dx = dets[0].box.x1 - box.x1, dy = dets[0].box.y2 - box.y2;
    sx += dx, sxx += dx * dx, sy += dy, syy += dy * dy;
  }
  const double sd_x = std::sqrt(sxx / n - (sx / n) * (sx / n)),
               sd_y = std::sqrt(syy / n - (sy / n) * (sy / n));
  EXPECT_NEAR(sd_x, 0.05 * 200, 0.1 * 0.05 * 200);
  EXPECT_NEAR(sd_y, 0.05 * 100, 0.1 * 0.05 * 100);
  EXPECT_NEAR(sx / n, 0, 6 * 10 / std::sqrt(double(n)));
  EXPECT_NEAR(sy / n, 0, 6 * 5 / std::sqrt(double(n)));
}

// Large visible boxes score highest, small or occluded ones lower, false positives lowest;
// with heavy noise every score is still clamped to [0, 1].
TEST(DetectorSim, ScoresFallForSmallAndOccludedBoxes) {
  DetectionSimConfig config = exact_detector();
  DetectorSim detector(config, Camera{}, hash3(5, 59));
  const std::vector<VisibleObject> objects = {{1, {100, 100, 250, 250}, 1.0},
                                              {2, {400, 100, 404, 112}, 1.0},
                                              {3, {700, 100, 850, 250}, 0.2}};
  std::map<float, double> mean;  // by x1
  const int n = 400;
  for (int f = 0; f < n; ++f)
    for (const auto& d : detector.detect(f, objects)) mean[d.box.x1] += d.score / n;
  ASSERT_EQ(mean.size(), 3u);
  EXPECT_NEAR(mean[100], 0.92, 0.02);
  EXPECT_LT(mean[400], mean[100] - 0.15);
  EXPECT_LT(mean[700], mean[100] - 0.15);
  EXPECT_GT(mean[400], 0.5);

  config.score_noise = 0.8;
  config.false_positives_per_frame = 3;
  DetectorSim noisy(config, Camera{}, hash3(5, 61));
  for (int f = 0; f < 300; ++f)
    for (const auto& d : noisy.detect(f, objects)) {
      EXPECT_GE(d.score, 0);
      EXPECT_LE(d.score, 1);
    }
}

// Boxes at the image border with heavy jitter are clipped to the image, degenerate ones dropped,
// and the rows parse back (positive sizes, scores in [0, 1], frames in order).
TEST(DetectorSim, ClippedRowsParseBack) {
  EXPECT_FALSE(clip_box({-20, 10, -5, 50}, 1242, 375));
  EXPECT_FALSE(clip_box({10, 374.5f, 30, 390}, 1242, 375));
  const auto inside = clip_box({-20, 10, 40, 400}, 1242, 375);
  ASSERT_TRUE(inside);
  EXPECT_EQ(key(*inside), key({0, 10, 40, 375}));

  DetectionSimConfig config;
  config.jitter = 0.5;
  config.false_positives_per_frame = 2;
  DetectorSim detector(config, Camera{}, hash3(5, 67));
  const std::vector<VisibleObject> edge = {{1, {0, 200, 4, 214}, 0.3},
                                           {2, {1230, 0, 1242, 375}, 1.0}};
  std::vector<data::Detection> all;
  for (int f = 0; f < 500; ++f)
    for (const auto& d : detector.detect(f, edge)) all.push_back(d);
  const std::string text = data::mot_detection_rows(all);
  const auto back = data::parse_mot_detections(text, "rows");
  ASSERT_EQ(back.size(), all.size());
  for (const auto& d : back) {
    EXPECT_GE(d.box.x1, 0);
    EXPECT_LE(d.box.x2, 1242.01);
  }
}

// Another seed gives other detections of the same objects.
TEST(DetectorSim, SeedChangesTheDetections) {
  const std::vector<VisibleObject> objects = {{1, {100, 100, 250, 250}, 1.0},
                                              {2, {400, 100, 450, 160}, 0.8}};
  auto rows = [&](uint64_t seed) {
    DetectorSim detector(DetectionSimConfig{}, Camera{}, seed);
    std::vector<data::Detection> all;
    for (int f = 0; f < 50; ++f)
      for (const auto& d : detector.detect(f, objects)) all.push_back(d);
    return data::mot_detection_rows(all);
  };
  EXPECT_EQ(rows(1), rows(1));
  EXPECT_NE(rows(1), rows(2));
}

}  // namespace
}  // namespace toi::synth
