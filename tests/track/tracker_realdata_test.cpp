// The tracker on real detections: MOT15 KITTI-17 and ETH-Sunnyday with the public Faster R-CNN
// detections SORT was published with, scored by the MOTChallenge metrics (eval/mot_metrics.h)
// against the MOT15 ground truth. The default track.* values must beat SORT's own output on the
// same detections in MOTA and IDF1 on both sequences.
#include <gtest/gtest.h>

#include "core/text.h"
#include "data/parsers.h"
#include "eval/mot_metrics.h"
#include "test_util.h"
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
  return {eval::evaluate_mot_sequence(name, gt, mot_boxes(track_detections(dets, TrackConfig{}))),
          eval::evaluate_mot_sequence(name + " (SORT)", gt, sort)};
}

class RealDataTracker : public testing::TestWithParam<const char*> {};

TEST_P(RealDataTracker, DefaultsBeatSortInMotaAndIdf1) {
  TOI_REQUIRE_SHARED_DATA();
  const Scores s = score_sequence(GetParam());
  std::printf("toi track:\n%sSORT:\n%s", eval::mot_table({s.ours}).c_str(), eval::mot_table({s.sort}).c_str());
  EXPECT_GT(s.ours.mota, s.sort.mota);
  EXPECT_GT(s.ours.idf1, s.sort.idf1);
}

INSTANTIATE_TEST_SUITE_P(Mot15, RealDataTracker, testing::Values("KITTI-17", "ETH-Sunnyday"),
                         [](const auto& info) { return std::string(info.param) == "KITTI-17" ? "Kitti17" : "EthSunnyday"; });

}  // namespace
}  // namespace toi::track
