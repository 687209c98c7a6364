// infer/precision.h: what `toi predict --precision` resolves to on this CPU and run folder.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "core/error.h"
#include "core/fs.h"
#include "infer/precision.h"
#include "model/int8_backbone.h"
#include "model/machine.h"
#include "run/int8_calibration.h"
#include "stream_fixture.h"
#include "test_util.h"

namespace toi::infer {
namespace {

TEST(Precision, ExplicitChoicesAndConfigAreKept) {
  ExperimentConfig config = test::tiny_config();
  config.model.precision = "bf16";
  config.infer.heads_precision = "fp32";
  PrecisionChoice c = choose_precision("config", config, "");
  EXPECT_EQ(c.backbones, "bf16");
  EXPECT_EQ(c.heads, "fp32");
  c = choose_precision("fp32", config, "");
  EXPECT_EQ(c.backbones, "fp32");
  EXPECT_EQ(c.heads, "fp32");
  c = choose_precision("int8", config, "");
  EXPECT_EQ(c.backbones, "int8");
  EXPECT_EQ(c.heads, "int8");
  apply_precision(c, config);
  EXPECT_EQ(config.model.precision, "int8");
  EXPECT_THROW(choose_precision("fp16", config, ""), Error);
  config.model.image_free = true;
  EXPECT_THROW(choose_precision("int8", config, ""), Error);
}

TEST(Precision, AutoTakesInt8BackbonesOnlyForACalibratedRunAndInt8HeadsWithVnni) {
  ExperimentConfig config = test::tiny_config();
  ::toi::test::TempDir folder;
  PrecisionChoice c = choose_precision("auto", config, folder.str());
  EXPECT_EQ(c.backbones, "fp32") << "1/8 width: too small for bf16 to pay; " << c.reason;
  const std::string why_fp32 = model::cpu_has_native_bf16() ? "too small for bf16" : "no native bf16";
  EXPECT_NE(c.reason.find(why_fp32), std::string::npos) << c.reason;
  EXPECT_EQ(c.heads, "fp32") << c.reason;
  config.model.backbone_width = 64;
  c = choose_precision("auto", config, folder.str());
  EXPECT_EQ(c.backbones, model::cpu_has_native_bf16() ? "bf16" : "fp32") << c.reason;
  const std::string heads = model::int8_full_range() ? "int8" : model::cpu_has_native_bf16() ? "bf16" : "fp32";
  EXPECT_EQ(c.heads, heads) << c.reason;
  EXPECT_NE(c.reason.find(heads + " heads"), std::string::npos) << c.reason;
  EXPECT_NE(c.reason.find("int8_calibration.json"), std::string::npos) << c.reason;
  atomic_write(run::calibration_path(folder.str()), "{}");
  c = choose_precision("auto", config, folder.str());
  EXPECT_EQ(c.backbones, "int8") << c.reason;
  EXPECT_NE(c.reason.find(model::int8_full_range() ? "8-bit" : "7-bit"), std::string::npos) << c.reason;
  ExperimentConfig image_free = config;
  image_free.model.image_free = true;
  EXPECT_NE(choose_precision("auto", image_free, folder.str()).backbones, "int8");
}

// Under ONEDNN_MAX_CPU_ISA below AVX-512 (how CI runs the AVX2 kernels on an AVX-512 machine)
// oneDNN has no bf16 kernels: bf16 is not offered (`toi bench` failed there with "could not
// create a primitive descriptor iterator"), and auto keeps fp32. The cap is read as oneDNN reads
// it, so this process's own oneDNN is unaffected by the setenv (it read the variable at start).
TEST(Precision, AnIsaCapBelowAvx512RulesOutBf16) {
  const char* before = std::getenv("ONEDNN_MAX_CPU_ISA");
  const std::string saved = before ? before : "";
  setenv("ONEDNN_MAX_CPU_ISA", "avx2", 1);
  EXPECT_EQ(model::onednn_isa_cap(), "AVX2");
  EXPECT_FALSE(model::cpu_has_bf16_kernels());
  EXPECT_FALSE(model::cpu_has_native_bf16());
  ExperimentConfig config = test::tiny_config();
  config.model.backbone_width = 64;
  ::toi::test::TempDir folder;
  EXPECT_EQ(choose_precision("auto", config, folder.str()).heads, "fp32");
  setenv("ONEDNN_MAX_CPU_ISA", "AVX512_CORE_BF16", 1);
  EXPECT_EQ(model::cpu_has_bf16_kernels(), model::cpu_has_flag("avx512bw"));
  EXPECT_EQ(model::cpu_has_native_bf16(), model::cpu_has_flag("avx512_bf16") || model::cpu_has_flag("amx_bf16"));
  if (before) setenv("ONEDNN_MAX_CPU_ISA", saved.c_str(), 1);
  else unsetenv("ONEDNN_MAX_CPU_ISA");
}

}  // namespace
}  // namespace toi::infer
