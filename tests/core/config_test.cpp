#include "config/experiment.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/fs.h"
#include "test_util.h"

namespace toi {

TEST(Config, DefaultsMatchThePaper) {
  ExperimentConfig c;
  EXPECT_EQ(c.data.clip_length, 16);
  EXPECT_EQ(c.model.input_size, 320);
  EXPECT_DOUBLE_EQ(c.model.beta, 2.2);
  EXPECT_DOUBLE_EQ(c.model.mask_b, 1.5);
  EXPECT_EQ(c.model.gate, "ste");
  EXPECT_EQ(c.train.batch_size, 8);
}

TEST(Config, OverrideLandsInTheRightField) {
  ExperimentConfig c;
  apply_override(c, "model.use_trg=false");
  apply_override(c, "model.alpha=0.01");
  apply_override(c, "prep.flow.method=farneback");
  apply_override(c, "data.test_drives=0001,0009");
  EXPECT_FALSE(c.model.use_trg);
  EXPECT_DOUBLE_EQ(c.model.alpha, 0.01);
  EXPECT_EQ(c.prep.flow.method, "farneback");
  ASSERT_EQ(c.data.test_drives.size(), 2u);
  EXPECT_EQ(c.data.test_drives[1], "0009");
}

TEST(Config, BadOverridesAreRefusedByName) {
  ExperimentConfig c;
  auto message = [&](const std::string& a) {
    try {
      apply_override(c, a);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("model.no_such_key=1").find("model.no_such_key"), std::string::npos);
  EXPECT_NE(message("model.use_trg=maybe").find("bool"), std::string::npos);
  EXPECT_NE(message("model.gate=open").find("hard | ste | soft"), std::string::npos);
  EXPECT_NE(message("train.epochs=ten").find("int"), std::string::npos);
  EXPECT_NE(message("novalue").find("section.key=value"), std::string::npos);
}

TEST(Config, YamlRoundTripAndInherit) {
  test::TempDir dir;
  ExperimentConfig c;
  c.model.use_disg = false;
  c.train.lr = 0.5;
  atomic_write(dir / "base.yaml", to_yaml(c));
  atomic_write(dir / "child.yaml", "inherit: base.yaml\nmodel:\n  use_trg: false\n");
  ExperimentConfig loaded = load_config(dir / "child.yaml");
  EXPECT_FALSE(loaded.model.use_disg);
  EXPECT_FALSE(loaded.model.use_trg);
  EXPECT_DOUBLE_EQ(loaded.train.lr, 0.5);
}

TEST(Config, UnknownYamlKeyNamesFileAndLine) {
  test::TempDir dir;
  atomic_write(dir / "bad.yaml", "model:\n  use_trg: true\n  use_tgr: false\n");
  try {
    load_config(dir / "bad.yaml");
    FAIL();
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("bad.yaml:3"), std::string::npos) << m;
    EXPECT_NE(m.find("model.use_tgr"), std::string::npos) << m;
  }
  atomic_write(dir / "bad2.yaml", "train:\n  epochs: many\n");
  EXPECT_THROW(load_config(dir / "bad2.yaml"), Error);
}

// data.sources: a YAML list of mappings (dirs relative to the file naming them), written back
// and read again unchanged; --set edits one element, appends one, or clears the list.
TEST(Config, ListOfSourcesReadsWritesAndOverrides) {
  test::TempDir dir;
  atomic_write(dir / "sub/a.yaml",
               "data:\n  sources:\n    - dir: ../ohnbar\n      format: ohnbar\n      weight: 0.5\n"
               "    - {dir: /abs/toi2, prefix: b-}\n");
  ExperimentConfig c = load_config(dir / "sub/a.yaml");
  ASSERT_EQ(c.data.sources.size(), 2u);
  EXPECT_EQ(c.data.sources[0].dir, std::filesystem::absolute(dir / "ohnbar").lexically_normal().string());
  EXPECT_EQ(c.data.sources[0].format, "ohnbar");
  EXPECT_DOUBLE_EQ(c.data.sources[0].weight, 0.5);
  EXPECT_EQ(c.data.sources[0].ohnbar_important_rank, 2);
  EXPECT_EQ(c.data.sources[1].dir, "/abs/toi2");
  EXPECT_EQ(c.data.sources[1].prefix, "b-");

  atomic_write(dir / "written.yaml", to_yaml(c));
  ExperimentConfig again = load_config(dir / "written.yaml");
  EXPECT_EQ(to_yaml(again), to_yaml(c));
  ExperimentConfig none;
  atomic_write(dir / "none.yaml", to_yaml(none));
  EXPECT_TRUE(load_config(dir / "none.yaml").data.sources.empty());

  apply_override(c, "data.sources[0].ohnbar_important_rank=1");
  apply_override(c, "data.sources[2].dir=/x");
  EXPECT_EQ(c.data.sources[0].ohnbar_important_rank, 1);
  ASSERT_EQ(c.data.sources.size(), 3u);
  EXPECT_EQ(c.data.sources[2].dir, "/x");
  EXPECT_EQ(c.data.sources[2].format, "toi");
  EXPECT_THROW(apply_override(c, "data.sources[5].dir=/y"), Error);      // not the next index
  EXPECT_THROW(apply_override(c, "data.sources[0].colour=red"), Error);  // no such key
  EXPECT_THROW(apply_override(c, "data.sources[0].format=csv"), Error);  // bad choice
  apply_override(c, "data.sources=[{dir: /z, format: ohnbar}]");
  ASSERT_EQ(c.data.sources.size(), 1u);
  EXPECT_EQ(c.data.sources[0].format, "ohnbar");
  apply_override(c, "data.sources=");
  EXPECT_TRUE(c.data.sources.empty());

  atomic_write(dir / "bad.yaml", "data:\n  sources:\n    - dir: x\n      formatt: toi\n");
  try {
    load_config(dir / "bad.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("data.sources[0].formatt"), std::string::npos) << e.what();
  }
  atomic_write(dir / "bad2.yaml", "data:\n  sources: [x]\n");
  EXPECT_THROW(load_config(dir / "bad2.yaml"), Error);
}

}  // namespace toi
