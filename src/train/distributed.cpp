#include "train/distributed.h"

// c10d's Gloo process group is only declared with USE_C10D_GLOO (LibTorch is built with it;
// the gloo headers come from Debian's libgloo-dev).
#define USE_C10D_GLOO 1
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <map>
#include <thread>

#include "core/error.h"
#include "core/text.h"

namespace toi::train {
namespace {

// ---- environment ------------------------------------------------------------------------
const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}

int env_int(const char* name, int fallback, int min_value) {
  const char* v = env(name);
  if (!v) return fallback;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (*end != '\0' || x < min_value || x > 1 << 20)
    throw Error(std::string("environment ") + name + "='" + v + "': expected an integer >= " +
                std::to_string(min_value));
  return static_cast<int>(x);
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
}

// The Gloo device: loopback for a local rendezvous, GLOO_SOCKET_IFNAME when given (as PyTorch),
// else the address this machine's hostname resolves to.
std::shared_ptr<::gloo::transport::Device> gloo_device(const WorldInfo& world) {
  if (const char* ifname = env("GLOO_SOCKET_IFNAME"))
    return ::c10d::ProcessGroupGloo::createDeviceForInterface(ifname);
  if (is_loopback(world.master_addr))
    return ::c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  return ::c10d::ProcessGroupGloo::createDefaultDevice();
}

std::string rank_name(const WorldInfo& w) {
  return "rank " + std::to_string(w.rank) + "/" + std::to_string(w.size);
}

// A dead peer or a timeout surfaces as some std::exception from Gloo; say what it means.
[[noreturn]] void collective_failed(const WorldInfo& w, const std::string& step,
                                    const std::exception& e, std::chrono::milliseconds timeout) {
  std::string what = e.what();
  if (const auto nl = what.find('\n'); nl != std::string::npos) what.resize(nl);
  throw Error("train: " + rank_name(w) + ": the gradient all-reduce of " + step +
              " failed: another rank stopped or is unreachable (waited at most " +
              std::to_string(timeout.count() / 1000) + " s, train.distributed.timeout_s): " + what +
              ". Every rank stops; continue with the same command and --resume");
}

// ---- launcher -----------------------------------------------------------------------------
volatile std::sig_atomic_t g_forward_signal = 0;
extern "C" void on_launcher_signal(int signal) { g_forward_signal = signal; }

pid_t spawn_rank(const std::vector<std::string>& args, const std::vector<std::string>& env_add) {
  std::vector<std::string> argv_s = args;
  argv_s[0] = "/proc/self/exe";
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s = env_add;
  for (char** e = environ; *e; ++e) {
    const std::string entry(*e);
    const std::string key = entry.substr(0, entry.find('='));
    const bool replaced = std::any_of(env_add.begin(), env_add.end(), [&](const std::string& a) {
      return a.compare(0, key.size() + 1, key + "=") == 0;
    });
    if (!replaced) env_s.push_back(entry);
  }
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw Error("train --nproc: fork failed");
  if (pid == 0) {
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  return pid;
}

int exit_code_of(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace

WorldInfo world_from_environment() {
  WorldInfo w;
  w.size = env_int("WORLD_SIZE", 1, 1);
  w.rank = env_int("RANK", 0, 0);
  w.local_rank = env_int("LOCAL_RANK", w.rank, 0);
  if (w.rank >= w.size)
    throw Error("environment RANK=" + std::to_string(w.rank) + ": expected < WORLD_SIZE=" +
                std::to_string(w.size));
  if (!w.distributed()) return w;
  const char* addr = env("MASTER_ADDR");
  if (!addr || !env("MASTER_PORT"))
    throw Error("environment WORLD_SIZE=" + std::to_string(w.size) +
                ": MASTER_ADDR and MASTER_PORT must name rank 0's host and a free port (as torchrun sets them)");
  w.master_addr = addr;
  w.master_port = env_int("MASTER_PORT", 0, 1);
  if (w.master_port > 65535)
    throw Error("environment MASTER_PORT=" + std::to_string(w.master_port) + ": expected a TCP port");
  return w;
}

// ---- ProcessGroup -------------------------------------------------------------------------
struct ProcessGroup::Impl {
  c10::intrusive_ptr<::c10d::Store> store;
  c10::intrusive_ptr<::c10d::ProcessGroupGloo> group;
};

ProcessGroup::ProcessGroup(const WorldInfo& world, const DistributedConfig& config)
    : world_(world), timeout_(std::chrono::milliseconds(int64_t(config.timeout_s) * 1000)) {
  if (config.timeout_s <= 0) throw Error("config: train.distributed.timeout_s must be positive");
  spdlog::info("train: {} joining the rendezvous at {}:{} (timeout {} s)", rank_name(world_),
               world_.master_addr, world_.master_port, config.timeout_s);
  try {
    ::c10d::TCPStoreOptions options;
    options.port = static_cast<std::uint16_t>(world_.master_port);
    options.isServer = world_.rank == 0;
    options.numWorkers = static_cast<size_t>(world_.size);
    options.waitWorkers = true;
    options.timeout = timeout_;
    impl_ = std::make_unique<Impl>();
    impl_->store = c10::make_intrusive<::c10d::TCPStore>(world_.master_addr, options);
    auto gloo = ::c10d::ProcessGroupGloo::Options::create(timeout_);
    gloo->devices.push_back(gloo_device(world_));
    impl_->group = c10::make_intrusive<::c10d::ProcessGroupGloo>(impl_->store, world_.rank,
                                                                 world_.size, gloo);
  } catch (const std::exception& e) {
    std::string what = e.what();
    if (const auto nl = what.find('\n'); nl != std::string::npos) what.resize(nl);
    throw Error("train: " + rank_name(world_) + ": cannot join the rendezvous at " +
                world_.master_addr + ":" + std::to_string(world_.master_port) + " within " +
                std::to_string(config.timeout_s) + " s (train.distributed.timeout_s): " + what);
  }
}

ProcessGroup::~ProcessGroup() = default;

void ProcessGroup::require_same(const std::string& what, const std::string& value) {
  const std::string key = "toi/check/" + std::to_string(checks_++) + "/";
  try {
    impl_->store->set(key + std::to_string(world_.rank),
                       std::vector<uint8_t>(value.begin(), value.end()));
    for (int r = 0; r < world_.size; ++r) {
      const auto bytes = impl_->store->get(key + std::to_string(r));
      if (std::string(bytes.begin(), bytes.end()) != value)
        throw Error("train: " + rank_name(world_) + ": rank " + std::to_string(r) + " has another " +
                    what + " than rank " + std::to_string(world_.rank) +
                    " (every rank must run the same command on the same data)");
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    collective_failed(world_, "the " + what + " check", e, timeout_);
  }
}

void ProcessGroup::all_reduce_sum(std::vector<torch::Tensor>& tensors, const std::string& step) {
  std::vector<c10::intrusive_ptr<::c10d::Work>> works;
  try {
    for (auto& t : tensors) {
      std::vector<at::Tensor> one{t};
      works.push_back(impl_->group->allreduce(one));
    }
    for (auto& w : works) w->wait(timeout_);
  } catch (const std::exception& e) {
    collective_failed(world_, step, e, timeout_);
  }
}

// ---- GradientReducer ----------------------------------------------------------------------
GradientReducer::GradientReducer(ProcessGroup& group, std::vector<torch::Tensor> params,
                                 int64_t bucket_bytes)
    : group_(group), params_(std::move(params)) {
  size_t i = 0;
  while (i < params_.size()) {
    const auto dtype = params_[i].scalar_type();
    const auto options = params_[i].options().requires_grad(false);
    Bucket b;
    int64_t numel = 0, bytes = 0;
    while (i < params_.size() && params_[i].scalar_type() == dtype &&
           (b.params.empty() || bytes + params_[i].nbytes() <= static_cast<size_t>(bucket_bytes))) {
      b.params.push_back(i);
      numel += params_[i].numel();
      bytes += params_[i].nbytes();
      ++i;
    }
    b.flat = torch::zeros({numel}, options);
    int64_t offset = 0;
    for (size_t p : b.params) {
      b.views.push_back(b.flat.narrow(0, offset, params_[p].numel()).view(params_[p].sizes()));
      offset += params_[p].numel();
    }
    buckets_.push_back(std::move(b));
  }
}

int64_t GradientReducer::bytes_per_step() const {
  int64_t bytes = 0;
  for (const auto& b : buckets_) bytes += b.flat.nbytes();
  return bytes + stats_count_ * int64_t(sizeof(double));
}

void GradientReducer::reduce(std::vector<double>& stats, const std::string& step) {
  const auto start = std::chrono::steady_clock::now();
  // stats: [user values..., one 0/1 per parameter: its gradient exists on this rank]
  const size_t n_user = stats.size();
  std::vector<double> packed = stats;
  for (const auto& p : params_) packed.push_back(p.grad().defined() ? 1.0 : 0.0);
  std::vector<torch::Tensor> tensors;
  for (auto& b : buckets_) {
    for (size_t k = 0; k < b.params.size(); ++k) {
      const auto& g = params_[b.params[k]].grad();
      if (g.defined()) b.views[k].copy_(g);
      else b.views[k].zero_();
    }
    tensors.push_back(b.flat);
  }
  auto stats_tensor = torch::tensor(packed, torch::kDouble);
  tensors.push_back(stats_tensor);
  group_.all_reduce_sum(tensors, step);

  const double* summed = stats_tensor.data_ptr<double>();
  for (size_t i = 0; i < n_user; ++i) stats[i] = summed[i];
  for (auto& b : buckets_) {
    for (size_t k = 0; k < b.params.size(); ++k) {
      auto& p = params_[b.params[k]];
      if (summed[n_user + b.params[k]] == 0) continue;  // no rank has this gradient
      if (p.grad().defined()) p.mutable_grad().copy_(b.views[k]);
      else p.mutable_grad() = b.views[k].clone();
    }
  }
  stats_count_ = static_cast<int64_t>(packed.size());
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ++calls_;
}

// ---- launcher -----------------------------------------------------------------------------
int free_loopback_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw Error("train --nproc: cannot open a socket to find a free port");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    close(fd);
    throw Error("train --nproc: cannot bind a loopback port for the rendezvous");
  }
  close(fd);
  return ntohs(addr.sin_port);
}

std::vector<std::string> own_command_line() {
  const std::string bytes = read_file("/proc/self/cmdline");
  std::vector<std::string> args;
  size_t begin = 0;
  for (size_t i = 0; i < bytes.size(); ++i)
    if (bytes[i] == '\0') {
      args.push_back(bytes.substr(begin, i - begin));
      begin = i + 1;
    }
  return args;
}

int launch_local_ranks(int nproc, const std::vector<std::string>& args, std::chrono::seconds grace) {
  if (nproc < 1) throw Error("train --nproc " + std::to_string(nproc) + ": expected >= 1");
  if (env("WORLD_SIZE") && std::string(env("WORLD_SIZE")) != "1")
    throw Error("train --nproc: WORLD_SIZE is already set (launched by torchrun?); drop --nproc");
  const std::string port = std::to_string(free_loopback_port());
  struct sigaction sa {}, old_int {}, old_term {};
  sa.sa_handler = on_launcher_signal;
  sigemptyset(&sa.sa_mask);
  g_forward_signal = 0;
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  std::map<pid_t, int> running;  // pid -> rank
  for (int r = 0; r < nproc; ++r)
    running[spawn_rank(args, {"WORLD_SIZE=" + std::to_string(nproc), "RANK=" + std::to_string(r),
                              "LOCAL_RANK=" + std::to_string(r), "MASTER_ADDR=127.0.0.1",
                              "MASTER_PORT=" + port})] = r;
  spdlog::info("train: started {} ranks (rendezvous 127.0.0.1:{})", nproc, port);
  int code = 0;
  bool forwarded = false;
  auto failed_at = std::chrono::steady_clock::time_point::max();
  while (!running.empty()) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const int rank = running[pid], c = exit_code_of(status);
      running.erase(pid);
      if (c != 0) {
        spdlog::error("train: rank {} exited with {}", rank, c);
        if (code == 0) code = c;
        failed_at = std::min(failed_at, std::chrono::steady_clock::now());
      }
      continue;
    }
    if (g_forward_signal != 0 && !forwarded) {
      for (const auto& [p, r] : running) kill(p, g_forward_signal);
      forwarded = true;
    }
    if (std::chrono::steady_clock::now() - failed_at > grace) {
      for (const auto& [p, r] : running) {
        spdlog::error("train: rank {} still runs {} s after another rank failed: killed", r,
                      grace.count());
        kill(p, SIGKILL);
      }
      failed_at = std::chrono::steady_clock::time_point::max();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  return code;
}

}  // namespace toi::train
