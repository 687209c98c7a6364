// The tracker on real detections: the six MOT15 sequences of ../shared/data/mot15 with the public
// Faster R-CNN detections SORT was published with, tracked at each sequence's frame rate (its
// seqinfo.ini, as `toi track` reads it), scored by the MOTChallenge metrics (eval/mot_metrics.h)
// against the MOT15 ground truth. The default track.* values (chosen by leave-one-sequence-out,
// scripts/track_select.sh) must beat SORT's own output on the same detections in MOTA and IDF1
// on every sequence, as docs/tracking.md says they do.
#include <gtest/gtest.h>

#include "core/text.h"
#include "data/parsers.h"
#include "eval/mot_metrics.h"
#include "test_util.h"
#include "track/seqinfo.h"
#include "track/tracker.h"

namespace toi::track {
namespace {

std::vector<eval::MotBox> mot_boxes(const std::vector<data::MotRow>& rows) {
  std::vector<eval::MotBox> out;
  for (const auto& r : rows) out.push_back({r.frame, r.track_id, r.box.x1, r.box.y1, r.box.width(), r.box.height()});
  return out;
}

struct Scores {
  eval::MotMetrics ours, sort;
};

Scores score_sequence(const std::string& name) {
  const std::string root = test::shared_data_dir() + "/mot15/" + name;
  const auto gt = mot_boxes(data::parse_mot(read_file(root + "/gt/gt.txt"), root + "/gt/gt.txt"));
  const auto dets = data::parse_mot_detections(read_file(root + "/det/det.txt"), root + "/det/det.txt");
  const auto sort = mot_boxes(data::parse_mot(read_file(root + "/sort.txt"), root + "/sort.txt"));
  TrackConfig config;
  config.fps = parse_seqinfo_fps(read_file(root + "/seqinfo.ini"), root + "/seqinfo.ini");
  return {eval::evaluate_mot_sequence(name, gt, mot_boxes(track_detections(dets, config))),
          eval::evaluate_mot_sequence(name + " (SORT)", gt, sort)};
}

// A sequence: its folder name and its test name.
struct Sequence {
  const char* name;
  const char* test_name;
};

class RealDataTracker : public testing::TestWithParam<Sequence> {};

TEST_P(RealDataTracker, DefaultsBeatSortInMotaAndIdf1) {
  TOI_REQUIRE_SHARED_DATA();
  const Sequence q = GetParam();
  const Scores s = score_sequence(q.name);
  std::printf("toi track:\n%sSORT:\n%s", eval::mot_table({s.ours}).c_str(), eval::mot_table({s.sort}).c_str());
  EXPECT_GT(s.ours.mota, s.sort.mota);
  EXPECT_GT(s.ours.idf1, s.sort.idf1);
}

// What holds (docs/tracking.md, final defaults): both metrics above SORT's on all six.
INSTANTIATE_TEST_SUITE_P(Mot15, RealDataTracker,
                         testing::Values(Sequence{"KITTI-17", "Kitti17"}, Sequence{"ETH-Sunnyday", "EthSunnyday"},
                                         Sequence{"ETH-Bahnhof", "EthBahnhof"}, Sequence{"PETS09-S2L1", "Pets09S2L1"},
                                         Sequence{"ADL-Rundle-6", "AdlRundle6"}, Sequence{"Venice-2", "Venice2"}),
                         [](const auto& info) { return std::string(info.param.test_name); });

// The overall row (counts summed over the six, as the devkit's): MOTA and IDF1 above SORT's
// (42.8 / 51.2 against 40.4 / 46.0, docs/tracking.md).
TEST(RealDataTrackerOverall, DefaultsBeatSortInMotaAndIdf1OverTheSixSequences) {
  TOI_REQUIRE_SHARED_DATA();
  std::vector<eval::MotMetrics> ours, sort;
  for (const char* name : {"KITTI-17", "ETH-Sunnyday", "ETH-Bahnhof", "PETS09-S2L1", "ADL-Rundle-6", "Venice-2"}) {
    const Scores s = score_sequence(name);
    ours.push_back(s.ours), sort.push_back(s.sort);
  }
  const eval::MotMetrics o = eval::overall_mot_metrics(ours), t = eval::overall_mot_metrics(sort);
  std::printf("toi track overall: MOTA %.2f IDF1 %.2f; SORT: MOTA %.2f IDF1 %.2f\n", o.mota, o.idf1, t.mota, t.idf1);
  EXPECT_GT(o.idf1, t.idf1);
  EXPECT_GT(o.mota, t.mota + 1.0);
}

}  // namespace
}  // namespace toi::track
