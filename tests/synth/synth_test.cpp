// Generated sets: every file is read back by the data layer's own parsers (and prep's readers),
// clips are built from them, generation is deterministic, the flow is the true motion, and the
// ego routes turn above beta for >= 16 frames.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text.h"
#include "data/dataset.h"
#include "data/parsers.h"
#include "data/rule_labels.h"
#include "prep/flow.h"
#include "synth/generate.h"
#include "synth/sim.h"
#include "test_util.h"

namespace toi::synth {
namespace {

namespace fs = std::filesystem;

std::string frame_file(const std::string& dir, int frame, const char* ext) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "/%010d%s", frame, ext);
  return dir + buf;
}

SynthConfig tiny_config(int seed) {
  SynthConfig c;
  c.drives = 2;
  c.frames = 30;
  c.seed = seed;
  return c;
}

// One small set (with flow) shared by the read-back tests.
class SynthSet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    SynthConfig c = tiny_config(5);
    c.flow = true;
    GenerateOptions o;
    o.preview = true;
    o.progress = false;
    stats_ = new SynthStats(generate(c, dir_->str(), o));
  }
  static void TearDownTestSuite() {
    delete stats_;
    delete dir_;
  }
  static std::string raw_drive(const std::string& id) {
    return dir_->str() + "/raw/2011_09_26/2011_09_26_drive_" + id + "_sync";
  }
  static test::TempDir* dir_;
  static SynthStats* stats_;
};
test::TempDir* SynthSet::dir_ = nullptr;
SynthStats* SynthSet::stats_ = nullptr;

TEST_F(SynthSet, AnnotationsParseAndClipsBuild) {
  data::DataConfig config;
  const auto drives = data::load_drives(dir_->str() + "/annotations/toi", dir_->str() + "/raw", config);
  ASSERT_EQ(drives.size(), 2u);
  int64_t rows = 0;
  for (const auto& d : drives) {
    EXPECT_FALSE(d.raw_dir.empty()) << d.id;
    EXPECT_EQ(d.num_frames, 30);
    EXPECT_EQ(d.image_width, 1242);
    EXPECT_EQ(d.image_height, 375);
    ASSERT_EQ(d.yaw_rate_deg_s.size(), 30u);
    ASSERT_FALSE(d.rows.empty());
    for (const auto& r : d.rows) {
      EXPECT_GE(r.obj_id, 1);
      EXPECT_TRUE(r.label == 0 || r.label == 1);
      EXPECT_GE(r.box.x1, 0);
      EXPECT_LE(r.box.x2, 1242);
      EXPECT_GE(r.box.y1, 0);
      EXPECT_LE(r.box.y2, 375);
      EXPECT_GE(r.box.height(), 10);
      EXPECT_FALSE(r.box.degenerate());
    }
    rows += static_cast<int64_t>(d.rows.size());
    const auto clips = data::build_clips(d, config);
    EXPECT_EQ(clips.size(), d.annotated_frames().size());
    for (const auto& clip : clips) {
      EXPECT_EQ(clip.frames.size(), 16u);
      for (const auto& o : clip.objects) EXPECT_EQ(o.boxes.size(), 16u);
    }
  }
  EXPECT_EQ(rows, stats_->labels);
}

TEST_F(SynthSet, RawFolderReadsLikeKitti) {
  for (const std::string id : {"0001", "0002"}) {
    const std::string raw = raw_drive(id);
    const auto oxts = data::read_oxts_folder(raw);
    ASSERT_EQ(oxts.size(), 30u);
    for (size_t i = 0; i < oxts.size(); ++i) {
      const auto& r = oxts[i];
      EXPECT_NEAR(r.values[0], 49.011, 0.05);  // latitude near Karlsruhe
      EXPECT_NEAR(r.values[1], 8.42, 0.08);
      EXPECT_GE(r.forward_speed(), -0.1);
      EXPECT_LT(r.forward_speed(), 20);
      EXPECT_LT(std::abs(r.yaw_rate_rad_s()), 1.2);
      EXPECT_NEAR(r.values[13], 9.81, 0.5);  // az includes gravity, as the real unit reports
      // velocity north/east consistent with heading and speed
      EXPECT_NEAR(std::hypot(r.values[6], r.values[7]), std::abs(r.values[8]), 0.2);
    }
    for (const char* ts : {"/oxts/timestamps.txt", "/image_02/timestamps.txt"}) {
      const auto t = data::parse_timestamps(read_file(raw + ts), raw + ts);
      ASSERT_EQ(t.size(), 30u);
      for (size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], 0.1, 0.005);
    }
    const cv::Mat image = cv::imread(frame_file(raw + "/image_02/data", 7, ".png"), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty());
    EXPECT_EQ(image.cols, 1242);
    EXPECT_EQ(image.rows, 375);
    EXPECT_EQ(image.type(), CV_8UC3);
  }
  EXPECT_TRUE(fs::exists(dir_->str() + "/raw/2011_09_26/calib_cam_to_cam.txt"));
  EXPECT_TRUE(fs::exists(dir_->str() + "/preview.png"));
}

TEST_F(SynthSet, LanesSemanticAndFlowRead) {
  const std::set<int> allowed = {0, 1, 2, 8, 9, 10, 11, 12, 13, 14, 18};
  int frames_with_lanes = 0;
  for (const std::string id : {"0001", "0002"}) {
    for (int f = 0; f < 30; ++f) {
      const std::string lanes_path = frame_file(dir_->str() + "/lanes/" + id, f, ".lines.txt");
      const auto lanes = data::parse_culane_lines(read_file(lanes_path), lanes_path);
      EXPECT_LE(lanes.size(), 4u);
      frames_with_lanes += !lanes.empty();
      for (const auto& lane : lanes)
        for (size_t i = 0; i < lane.points.size(); ++i) {
          EXPECT_GE(lane.points[i].first, 0);
          EXPECT_LT(lane.points[i].first, 1242);
          if (i) {
            EXPECT_LT(lane.points[i].second, lane.points[i - 1].second) << "points go bottom to top";
          }
        }
      const cv::Mat sem = cv::imread(frame_file(dir_->str() + "/semantic/" + id, f, ".png"), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(sem.type(), CV_8UC1);
      ASSERT_EQ(sem.size(), cv::Size(1242, 375));
      if (f == 10) {
        double lo, hi;
        cv::minMaxLoc(sem, &lo, &hi);
        for (int v = 0; v < sem.rows; v += 7)
          for (int u = 0; u < sem.cols; u += 7) EXPECT_TRUE(allowed.count(sem.at<uint8_t>(v, u)));
        EXPECT_EQ(sem.at<uint8_t>(370, 621), 0) << "road under the ego";
        EXPECT_EQ(sem.at<uint8_t>(2, 621), 10) << "sky at the top (or a building)";
      }
      const std::string flo = frame_file(dir_->str() + "/flow/" + id, f, ".flo");
      if (f == 0) {
        EXPECT_FALSE(fs::exists(flo)) << "no flow into the first frame";
        continue;
      }
      if (f % 10) continue;
      const cv::Mat flow = prep::read_flo(flo);
      ASSERT_EQ(flow.size(), cv::Size(1242, 375));
      ASSERT_EQ(flow.type(), CV_32FC2);
    }
  }
  EXPECT_GT(frames_with_lanes, 40);
}

// The true flow warps frame t back onto frame t-1 far better than no motion does.
TEST_F(SynthSet, FlowIsTheTrueMotion) {
  const std::string dir = raw_drive("0001") + "/image_02/data";
  for (int f : {10, 20}) {
    cv::Mat prev = cv::imread(frame_file(dir, f - 1, ".png"), cv::IMREAD_GRAYSCALE);
    cv::Mat next = cv::imread(frame_file(dir, f, ".png"), cv::IMREAD_GRAYSCALE);
    const cv::Mat flow = prep::read_flo(frame_file(dir_->str() + "/flow/0001", f, ".flo"));
    cv::Mat map(flow.size(), CV_32FC2);
    for (int v = 0; v < flow.rows; ++v)
      for (int u = 0; u < flow.cols; ++u) map.at<cv::Vec2f>(v, u) = cv::Vec2f(u, v) + flow.at<cv::Vec2f>(v, u);
    cv::Mat warped;
    cv::remap(next, warped, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(-1));
    double err_flow = 0, err_static = 0;
    int n = 0;
    for (int v = 180; v < flow.rows; ++v)  // the ground ahead: textured, always moving
      for (int u = 0; u < flow.cols; ++u) {
        const cv::Vec2f m = map.at<cv::Vec2f>(v, u);
        if (m[0] < 1 || m[1] < 1 || m[0] > flow.cols - 2 || m[1] > flow.rows - 2) continue;
        err_flow += std::abs(double(warped.at<uint8_t>(v, u)) - prev.at<uint8_t>(v, u));
        err_static += std::abs(double(next.at<uint8_t>(v, u)) - prev.at<uint8_t>(v, u));
        ++n;
      }
    ASSERT_GT(n, 100000);
    EXPECT_LT(err_flow / n, 0.6 * err_static / n) << "frame " << f;
    EXPECT_LT(err_flow / n, 6.0) << "frame " << f;
  }
}

TEST_F(SynthSet, LabelProvenanceMatchesTheAnnotations) {
  const auto j = nlohmann::json::parse(read_file(dir_->str() + "/synth_labels.json"));
  int64_t rows = 0;
  const std::set<std::string> rules = {"bottom_up", "traffic_rule", "semantic_context", "static_roadside", "intention"};
  for (const auto& [id, labels] : j["drives"].items()) {
    const std::string path = dir_->str() + "/annotations/toi/" + id + ".txt";
    const auto ann = data::parse_toi(read_file(path), path);
    ASSERT_EQ(ann.size(), labels.size());
    std::set<std::pair<int, int>> keys;
    for (const auto& a : ann) keys.insert({a.frame, a.obj_id});
    for (const auto& l : labels) {
      EXPECT_TRUE(keys.count({l[0].get<int>(), l[1].get<int>()}));
      EXPECT_TRUE(rules.count(l[3].get<std::string>()));
    }
    rows += static_cast<int64_t>(labels.size());
  }
  EXPECT_EQ(rows, stats_->labels);
  EXPECT_EQ(j["stats"]["labels"].get<int64_t>(), stats_->labels);
}

// The side file (annotations/rules/XXXX.txt) has one row per TOI row, the same label, a rule
// that agrees with synth_labels.json (`none` where the bottom-up default decided), and its
// counterfactual labels differ from the label only where the changed fact is the deciding one.
TEST_F(SynthSet, RuleSideFileMatchesTheAnnotationsAndProvenance) {
  const auto j = nlohmann::json::parse(read_file(dir_->str() + "/synth_labels.json"));
  int64_t none = 0, flips = 0;
  for (const auto& [id, labels] : j["drives"].items()) {
    const std::string toi_path = dir_->str() + "/annotations/toi/" + id + ".txt";
    const std::string rules_path = dir_->str() + "/annotations/rules/" + id + ".txt";
    const auto ann = data::parse_toi(read_file(toi_path), toi_path);
    const auto rules = data::parse_rule_labels(read_file(rules_path), rules_path);
    ASSERT_EQ(rules.size(), ann.size()) << rules_path;
    std::map<std::pair<int, int>, std::string> provenance;
    for (const auto& l : labels) provenance[{l[0].get<int>(), l[1].get<int>()}] = l[3].get<std::string>();
    for (size_t i = 0; i < ann.size(); ++i) {
      const auto& r = rules[i];
      ASSERT_EQ(r.frame, ann[i].frame);
      ASSERT_EQ(r.obj_id, ann[i].obj_id);
      EXPECT_EQ(r.label, ann[i].label);
      const std::string& decided = provenance.at({r.frame, r.obj_id});
      if (r.rule == "none") {
        ++none;
        EXPECT_EQ(decided, "bottom_up");
        EXPECT_EQ(r.label ^ static_cast<int>(r.noise_flipped), 0);
      } else {
        EXPECT_EQ(r.rule, decided);
      }
      const int rule_label = r.label ^ static_cast<int>(r.noise_flipped);
      if (r.straight != rule_label) {
        ++flips;
        EXPECT_EQ(r.rule, "intention") << "straight";
      }
      if (r.no_solid != rule_label) {
        ++flips;
        EXPECT_EQ(r.rule, "traffic_rule") << "no_solid";
      }
      if (r.sidewalk != rule_label) {
        ++flips;
        EXPECT_EQ(r.rule, "semantic_context") << "sidewalk";
      }
    }
  }
  EXPECT_GT(none, 0);
  EXPECT_GT(flips, 0);
  // Round trip: the text the writer makes parses back to the same rows.
  const std::string path = dir_->str() + "/annotations/rules/0001.txt";
  const auto rows = data::parse_rule_labels(read_file(path), path);
  EXPECT_EQ(data::format_rule_labels(rows), read_file(path));
}

TEST(SynthDeterminism, SameSeedSameBytesOtherSeedDiffers) {
  test::TempDir a, b, c;
  GenerateOptions o;
  o.progress = false;
  SynthConfig config = tiny_config(11);
  config.drives = 1;
  config.frames = 20;
  config.semantic = false;
  generate(config, a.str(), o);
  config.threads = 1;
  generate(config, b.str(), o);
  config.seed = 12;
  generate(config, c.str(), o);
  const std::string raw = "/raw/2011_09_26/2011_09_26_drive_0001_sync";
  for (const std::string& rel : {std::string("/annotations/toi/0001.txt"), raw + "/oxts/timestamps.txt",
                                raw + "/oxts/data/0000000013.txt", raw + "/image_02/data/0000000013.png",
                                std::string("/lanes/0001/0000000013.lines.txt"), std::string("/synth_labels.json"),
                                std::string("/detections/0001.txt")}) {
    EXPECT_EQ(read_file(a.str() + rel), read_file(b.str() + rel)) << rel;
  }
  for (int f = 0; f < 20; ++f) {
    const std::string rel = frame_file(raw + "/oxts/data", f, ".txt");
    EXPECT_EQ(read_file(a.str() + rel), read_file(b.str() + rel)) << rel;
  }
  EXPECT_NE(read_file(a.str() + "/annotations/toi/0001.txt"), read_file(c.str() + "/annotations/toi/0001.txt"));
  EXPECT_NE(read_file(a.str() + "/detections/0001.txt"), read_file(c.str() + "/detections/0001.txt"));
  const std::string oxts = raw + "/oxts/data/0000000013.txt";
  EXPECT_NE(read_file(a.str() + oxts), read_file(c.str() + oxts));
}

// Without rendering: every drive long enough turns above beta for >= 16 frames and drives straight.
TEST(SynthRoutes, DrivesTurnAboveBetaAndGoStraight) {
  SynthConfig config;
  for (int seed = 1; seed <= 4; ++seed) {
    const City city(hash3(seed, 1), 1000);
    DriveSim sim(city, config, hash3(seed, 2), 350);
    int run = 0, longest = 0, straight = 0;
    for (int f = 0; f < 350; ++f) {
      if (f) sim.step();
      const double yaw = sim.ego_facts().yaw_rate_deg_s;
      run = std::abs(yaw) > config.rules.beta_deg_s ? run + 1 : 0;
      longest = std::max(longest, run);
      straight += std::abs(yaw) <= config.rules.beta_deg_s;
      ASSERT_LT(std::abs(yaw), 60.0);
      ASSERT_GE(sim.ego().v, 0.0);
    }
    EXPECT_GE(longest, 16) << "seed " << seed;
    EXPECT_GE(straight, 100) << "seed " << seed;
    EXPECT_GE(sim.maneuvers().size(), 2u);
  }
}

TEST(SynthScenarios, SelectionAndUnknownNames) {
  SynthConfig config;
  config.scenarios = {"pedestrians"};
  const City city(hash3(3, 1), 800);
  DriveSim sim(city, config, hash3(3, 2), 60);
  int persons = 0;
  for (int f = 0; f < 30; ++f) {
    sim.step();
    for (const auto& a : sim.agents()) {
      EXPECT_EQ(a.kind, ObjectKind::kPedestrian);
      ++persons;
    }
  }
  EXPECT_GT(persons, 0);
  EXPECT_THROW(Scenarios::from_names({"pedestrians", "dragons"}), Error);
  const Scenarios all = Scenarios::from_names({});
  EXPECT_TRUE(all.following && all.intersection && all.parked);
}

}  // namespace
}  // namespace toi::synth
