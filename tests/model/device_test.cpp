// model.device: cpu is a torch::Device; cuda is a clear toi::Error on a LibTorch without CUDA
// (and the local rank's GPU where there is one).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"
#include "model/importance_net.h"

namespace toi::model {
namespace {

TEST(DeviceOf, CpuByDefault) {
  ModelConfig config;
  EXPECT_EQ(config.device, "cpu");
  EXPECT_EQ(device_of(config), torch::Device(torch::kCPU));
}

TEST(DeviceOf, CudaIsRefusedClearlyWithoutCuda) {
  ModelConfig config;
  config.device = "cuda";
  if (torch::cuda::is_available()) {
    EXPECT_TRUE(device_of(config, 1).is_cuda());
    return;
  }
  try {
    device_of(config);
    FAIL() << "cuda accepted without CUDA";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("model.device=cuda: this LibTorch has no CUDA"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace toi::model
