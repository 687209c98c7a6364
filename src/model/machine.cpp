#include "model/machine.h"

#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "model/onednn_gemm.h"

namespace toi::model {
namespace {

constexpr int64_t kGemm = 2048;
constexpr int64_t kConvBatch = 4, kConvChannels = 128, kConvSize = 80;

std::string cpuinfo_line(const std::string& key) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) {
      const auto colon = line.find(':');
      return colon == std::string::npos ? "" : line.substr(line.find_first_not_of(' ', colon + 1));
    }
  return "";
}

}  // namespace

double best_gflops(const std::function<void()>& f, double flops) {
  f();
  double best = 1e30;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return flops / best / 1e9;
}

namespace {
// Sum of 64-bit words [begin, end), four independent sums so that loads, not adds, set the pace.
uint64_t sum_words(const uint64_t* w, int64_t begin, int64_t end) {
  uint64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  for (int64_t i = begin; i + 4 <= end; i += 4) {
    s0 += w[i];
    s1 += w[i + 1];
    s2 += w[i + 2];
    s3 += w[i + 3];
  }
  return s0 + s1 + s2 + s3;
}
}  // namespace

double measure_read_gbps(int64_t bytes) {
  const int64_t words = bytes / 64 * 8;  // whole 64-byte lines
  torch::Tensor buffer = torch::ones({words}, torch::kInt64);  // written once: every page is mapped
  const auto* w = reinterpret_cast<const uint64_t*>(buffer.data_ptr<int64_t>());
  std::atomic<uint64_t> sink{0};
  const double gigabytes = static_cast<double>(words) * 8;  // best_gflops divides by 1e9
  return best_gflops(
      [&] {
        at::parallel_for(0, words / 8, 1, [&](int64_t b, int64_t e) { sink += sum_words(w, b * 8, e * 8); });
      },
      gigabytes);
}

double MachineRate::peak() const { return std::max({sgemm_gflops, conv3x3_gflops, bf16_gemm_gflops}); }

MachineRate measure_machine_rate(bool with_bf16) {
  torch::NoGradGuard no_grad;
  MachineRate rate;
  const double gemm_flops = 2.0 * kGemm * kGemm * kGemm;
  torch::Tensor a = torch::randn({kGemm, kGemm}), b = torch::randn({kGemm, kGemm});
  const GemmBackend before = gemm_backend();
  for (GemmBackend backend : {GemmBackend::kBlas, GemmBackend::kOneDnn}) {
    set_gemm_backend(backend);
    rate.sgemm_gflops = std::max(rate.sgemm_gflops, best_gflops([&] { torch::mm(a, b); }, gemm_flops));
  }
  set_gemm_backend(before);
  torch::Tensor x = torch::randn({kConvBatch, kConvChannels, kConvSize, kConvSize}).contiguous(at::MemoryFormat::ChannelsLast);
  torch::Tensor w = torch::randn({kConvChannels, kConvChannels, 3, 3}).contiguous(at::MemoryFormat::ChannelsLast);
  const double conv_flops = 2.0 * kConvBatch * kConvChannels * kConvChannels * 9 * kConvSize * kConvSize;
  rate.conv3x3_gflops = best_gflops([&] { torch::conv2d(x, w, {}, 1, 1); }, conv_flops);
  if (with_bf16 && cpu_has_bf16_kernels()) {
    torch::Tensor a16 = a.to(torch::kBFloat16), b16 = b.to(torch::kBFloat16);
    rate.bf16_gemm_gflops = best_gflops([&] { torch::mm(a16, b16); }, gemm_flops);
  }
  return rate;
}

std::string onednn_isa_cap() {
  for (const char* name : {"ONEDNN_MAX_CPU_ISA", "DNNL_MAX_CPU_ISA"}) {
    const char* v = std::getenv(name);
    if (!v || !*v) continue;
    std::string isa(v);
    for (char& c : isa) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return isa;
  }
  return "";
}

namespace {
// Whether the cap lets oneDNN use AVX-512 (every oneDNN AVX-512 ISA name starts AVX512_CORE).
bool cap_allows_avx512(const std::string& cap) {
  return cap.empty() || cap == "ALL" || cap.rfind("AVX512_CORE", 0) == 0;
}
}  // namespace

bool cpu_has_bf16_kernels() {
#if defined(__x86_64__) && defined(__GNUC__)
  return __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512dq") && cap_allows_avx512(onednn_isa_cap());
#else
  return false;
#endif
}

bool cpu_has_flag(const std::string& flag) {
  static const std::string flags = " " + cpuinfo_line("flags") + " ";
  return flags.find(" " + flag + " ") != std::string::npos;
}

bool cpu_has_avx512bw() {
  static const bool has = cpu_has_flag("avx512f") && cpu_has_flag("avx512bw");
  return has;
}

bool cpu_has_native_bf16() {
  const std::string cap = onednn_isa_cap();
  const bool allowed = cap.empty() || cap == "ALL" || cap == "AVX512_CORE_BF16" || cap == "AVX512_CORE_FP16" ||
                       cap.find("AMX") != std::string::npos;
  return allowed && (cpu_has_flag("avx512_bf16") || cpu_has_flag("amx_bf16"));
}

std::string cpu_description() {
  const std::string name = cpuinfo_line("model name");
  std::istringstream flags(" " + cpuinfo_line("flags") + " ");
  std::string flag, present;
  const std::string wanted = " avx2 fma avx_vnni avx512f avx512bw avx512_vnni avx512_bf16 amx_bf16 amx_int8 ";
  while (flags >> flag)
    if (wanted.find(" " + flag + " ") != std::string::npos) present += (present.empty() ? "" : ", ") + flag;
  return name.empty() ? present : name + " (" + present + ")";
}

}  // namespace toi::model
