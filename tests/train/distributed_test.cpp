// train/distributed.h in one process: torchrun's environment, and two ranks on two threads over
// loopback summing gradients in buckets (undefined gradients, statistics), a rendezvous that
// times out instead of hanging.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "core/error.h"
#include "train/distributed.h"

namespace toi::train {
namespace {

struct ScopedEnv {
  explicit ScopedEnv(std::vector<std::pair<std::string, std::string>> vars) : vars_(std::move(vars)) {
    for (const auto& [k, v] : vars_) setenv(k.c_str(), v.c_str(), 1);
  }
  ~ScopedEnv() {
    for (const auto& [k, v] : vars_) unsetenv(k.c_str());
  }
  std::vector<std::pair<std::string, std::string>> vars_;
};

TEST(WorldFromEnvironment, AloneWithoutTorchrunVariables) {
  const WorldInfo w = world_from_environment();
  EXPECT_EQ(w.size, 1);
  EXPECT_EQ(w.rank, 0);
  EXPECT_FALSE(w.distributed());
}

TEST(WorldFromEnvironment, ReadsTorchrunVariables) {
  ScopedEnv env({{"WORLD_SIZE", "4"}, {"RANK", "3"}, {"LOCAL_RANK", "1"},
                 {"MASTER_ADDR", "10.0.0.7"}, {"MASTER_PORT", "29400"}});
  const WorldInfo w = world_from_environment();
  EXPECT_EQ(w.size, 4);
  EXPECT_EQ(w.rank, 3);
  EXPECT_EQ(w.local_rank, 1);
  EXPECT_EQ(w.master_addr, "10.0.0.7");
  EXPECT_EQ(w.master_port, 29400);
}

TEST(WorldFromEnvironment, RefusesBadValues) {
  {
    ScopedEnv env({{"WORLD_SIZE", "2"}, {"RANK", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}});
    EXPECT_THROW(world_from_environment(), Error);
  }
  {
    ScopedEnv env({{"WORLD_SIZE", "two"}, {"RANK", "0"}});
    EXPECT_THROW(world_from_environment(), Error);
  }
  {
    ScopedEnv env({{"WORLD_SIZE", "2"}, {"RANK", "1"}});  // no MASTER_ADDR / MASTER_PORT
    EXPECT_THROW(world_from_environment(), Error);
  }
}

TEST(GradientReducer, TwoRanksSumGradientsInBuckets) {
  const int port = free_loopback_port();
  DistributedConfig config;
  config.timeout_s = 30;
  struct Out {
    std::vector<torch::Tensor> grads;
    std::vector<double> stats;
    int buckets = 0;
    int64_t bytes = 0;
  } out[2];
  auto rank_main = [&](int rank) {
    WorldInfo w;
    w.size = 2;
    w.rank = rank;
    w.master_port = port;
    ProcessGroup group(w, config);
    // a: [2, 3], b: [5], c: [4] (c has a gradient on no rank), float32
    std::vector<torch::Tensor> params = {torch::zeros({2, 3}, torch::requires_grad()),
                                         torch::zeros({5}, torch::requires_grad()),
                                         torch::zeros({4}, torch::requires_grad())};
    params[0].mutable_grad() = torch::full({2, 3}, 1.0f + rank);
    if (rank == 0) params[1].mutable_grad() = torch::arange(5, torch::kFloat);  // rank 1: none
    GradientReducer reducer(group, params, /*bucket_bytes=*/36);  // a (24 B) alone, then b + c
    std::vector<double> stats = {0.25 + rank, double(rank)};
    reducer.reduce(stats, "test step");
    out[rank] = {{params[0].grad(), params[1].grad(), params[2].grad()}, stats, reducer.buckets(),
                 reducer.bytes_per_step()};
  };
  std::thread t1(rank_main, 1);
  rank_main(0);
  t1.join();
  for (int r = 0; r < 2; ++r) {
    SCOPED_TRACE("rank " + std::to_string(r));
    EXPECT_EQ(out[r].buckets, 2);
    EXPECT_EQ(out[r].bytes, (6 + 5 + 4) * 4 + (2 + 3) * 8);  // grads + stats and 3 flags
    EXPECT_TRUE(torch::equal(out[r].grads[0], torch::full({2, 3}, 3.0f)));
    ASSERT_TRUE(out[r].grads[1].defined());
    EXPECT_TRUE(torch::equal(out[r].grads[1], torch::arange(5, torch::kFloat)));
    EXPECT_FALSE(out[r].grads[2].defined());
    EXPECT_DOUBLE_EQ(out[r].stats[0], 1.5);
    EXPECT_DOUBLE_EQ(out[r].stats[1], 1.0);
  }
}

TEST(ProcessGroup, RendezvousWithoutThePeerTimesOut) {
  WorldInfo w;
  w.size = 2;
  w.master_port = free_loopback_port();
  DistributedConfig config;
  config.timeout_s = 2;
  const auto start = std::chrono::steady_clock::now();
  try {
    ProcessGroup group(w, config);
    FAIL() << "the rendezvous returned without rank 1";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot join the rendezvous"), std::string::npos) << e.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 10.0);
}

}  // namespace
}  // namespace toi::train
