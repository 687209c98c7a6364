#include "track/seqinfo.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/text.h"
#include "test_util.h"

namespace toi::track {
namespace {

TEST(Seqinfo, ReadsTheFrameRate) {
  EXPECT_DOUBLE_EQ(parse_seqinfo_fps("[Sequence]\nname=X\nframeRate = 14\r\nseqLength=354\n", "x.ini"), 14);
  EXPECT_THROW(parse_seqinfo_fps("[Sequence]\nname=X\n", "x.ini"), toi::Error);
  EXPECT_THROW(parse_seqinfo_fps("frameRate=0\n", "x.ini"), toi::Error);
  EXPECT_THROW(parse_seqinfo_fps("frameRate=fast\n", "x.ini"), toi::Error);
}

TEST(Seqinfo, FoundBesideAMotDetectionsFile) {
  TOI_REQUIRE_SHARED_DATA();
  const auto ini = seqinfo_beside(test::shared_data_dir() + "/mot15/Venice-2/det/det.txt");
  ASSERT_TRUE(ini.has_value());
  EXPECT_DOUBLE_EQ(parse_seqinfo_fps(read_file(*ini), *ini), 30);
  EXPECT_FALSE(seqinfo_beside("/nonexistent/a/b.txt").has_value());
}

}  // namespace
}  // namespace toi::track
