#include "model/machine.h"

#include <torch/torch.h>

#include <algorithm>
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
