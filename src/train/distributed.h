#pragma once
// Data-parallel training on torch.distributed's c10d: a Gloo process group over a TCPStore
// rendezvous, torchrun's environment convention, bucketed gradient all-reduce, and the local
// launcher behind `toi train --nproc N`.
//
// With WORLD_SIZE unset (or 1) nothing here runs: a single process needs no network at all.
// Every rank runs the same trainer loop (train/trainer.cpp) on its shard of each global batch;
// the summed gradients make every rank take the same optimiser step (docs/training.md).
#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "train/config.h"

namespace toi::train {

// Who this process is, from torchrun's environment: WORLD_SIZE, RANK, LOCAL_RANK, MASTER_ADDR,
// MASTER_PORT. All unset = one process (size 1).
struct WorldInfo {
  int size = 1;
  int rank = 0;
  int local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  bool distributed() const { return size > 1; }
};

// Reads the environment; throws toi::Error naming the variable when a value is malformed or
// inconsistent (RANK >= WORLD_SIZE, WORLD_SIZE > 1 without MASTER_ADDR / MASTER_PORT).
WorldInfo world_from_environment();

// One Gloo process group. The constructor is the rendezvous: rank 0 serves the TCPStore at
// MASTER_ADDR:MASTER_PORT, every rank connects, and Gloo pairs them up (loopback device when
// MASTER_ADDR is local; GLOO_SOCKET_IFNAME names another interface). Every wait (rendezvous,
// collective) is bounded by config.timeout_s; a dead peer is an error, not a hang.
class ProcessGroup {
 public:
  ProcessGroup(const WorldInfo& world, const DistributedConfig& config);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const { return world_.rank; }
  int size() const { return world_.size; }

  // Throws the same toi::Error on every rank unless all ranks pass the same `value` for `what`
  // (config, data, checkpoint): a mismatch between machines is named, not trained through.
  void require_same(const std::string& what, const std::string& value);

  // Sums `tensors` (CPU or the group's device) over the ranks in place, as one collective each,
  // all in flight at once. `step` names the failing step in the error.
  void all_reduce_sum(std::vector<torch::Tensor>& tensors, const std::string& step);

 private:
  struct Impl;  // the c10d store and process group (distributed.cpp)
  WorldInfo world_;
  std::chrono::milliseconds timeout_;
  std::unique_ptr<Impl> impl_;
  int64_t checks_ = 0;  // require_same calls so far (keys are unique per call)
};

// Sums the gradients of `params` over the ranks, in flat buckets of about config.bucket_mb
// (consecutive parameters of one dtype), with a few statistics of the step beside them (loss
// sums, a stop flag, which gradients exist). A gradient that exists on no rank stays undefined
// (the optimiser skips it, as in a single process); one that exists on some ranks is summed with
// zeros from the others.
class GradientReducer {
 public:
  GradientReducer(ProcessGroup& group, std::vector<torch::Tensor> params, int64_t bucket_bytes);

  // After backward: sums the gradients in place and `stats` (this rank's values in, the sums over
  // ranks out). `step` names the step in errors.
  void reduce(std::vector<double>& stats, const std::string& step);

  int buckets() const { return static_cast<int>(buckets_.size()); }
  int64_t bytes_per_step() const;      // gradient and statistics bytes each rank sends per step
  double seconds() const { return seconds_; }  // wall time inside reduce() so far
  int64_t calls() const { return calls_; }     // reduce() calls so far

 private:
  struct Bucket {
    torch::Tensor flat;                // [numel] of the bucket's dtype
    std::vector<size_t> params;        // indices into params_
    std::vector<torch::Tensor> views;  // flat's slice of each parameter, shaped like it
  };
  ProcessGroup& group_;
  std::vector<torch::Tensor> params_;
  std::vector<Bucket> buckets_;
  int64_t stats_count_ = 0;  // last stats size (for bytes_per_step)
  double seconds_ = 0;
  int64_t calls_ = 0;
};

// `toi train --nproc N` on one machine: runs N copies of this program (`args` = its command line
// without --nproc) with WORLD_SIZE, RANK, LOCAL_RANK, MASTER_ADDR=127.0.0.1 and a free
// MASTER_PORT set, forwards SIGINT/SIGTERM to them, and waits. When a rank fails, the others get
// `grace` to stop on their own (they notice the dead peer), then SIGKILL. Returns the exit code to
// use: 0 when every rank succeeded, else the first failing rank's (128 + signal if killed).
int launch_local_ranks(int nproc, const std::vector<std::string>& args,
                       std::chrono::seconds grace);

// A TCP port on 127.0.0.1 that nothing listens on now (bound and released: for a local
// rendezvous, as torchrun's --standalone picks one).
int free_loopback_port();

// This program's command line (argv[0] the executable), from /proc/self/cmdline.
std::vector<std::string> own_command_line();

}  // namespace toi::train
