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

}  // namespace toi
