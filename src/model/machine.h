#pragma once
// What this CPU can do, measured in process: the rates a benchmark's stages are held against
// (`toi bench`, bench/model_bench, bench/train_bench), and whether bf16 has fast kernels here.
#include <functional>
#include <string>

namespace toi::model {

struct MachineRate {
  double sgemm_gflops = 0;      // best of a 2048^3 fp32 matrix product through BLAS and oneDNN
  double conv3x3_gflops = 0;    // a 3x3 convolution, 128 -> 128 channels, 4 x 80 x 80, channels-last
  double bf16_gemm_gflops = 0;  // a 2048^3 bf16 product in oneDNN; 0 where the CPU has no bf16 kernels
  double int8_conv3x3_gops = 0; // the 3x3 convolution in int8 (ONEDNN quantized engine); 0 when not measured
  double read_gbps = 0;         // reading a 256 MiB buffer once, all threads (measure_read_gbps): the rate
                                // weights too large for the caches stream in at; 0 when not measured
  double peak() const;          // the largest of the three
};

// GFLOP/s (or GOP/s) of `f`, which does `flops` operations: the best of 5 timed calls after one
// warm-up call, at the current number of threads.
double best_gflops(const std::function<void()>& f, double flops);

// Best of 5 timed calls after a warm-up, at the current number of threads; restores the GEMM
// backend. About 1 s (fp32 only) to 2 s.
MachineRate measure_machine_rate(bool with_bf16);
// GB/s of reading `bytes` (rounded down to whole 64-byte lines) once, split over the current
// threads: the best of 5 passes after one warm-up pass.
double measure_read_gbps(int64_t bytes = int64_t{256} << 20);

// The ISA oneDNN is capped at: ONEDNN_MAX_CPU_ISA (or DNNL_MAX_CPU_ISA) upper-cased, e.g.
// "AVX2", "AVX512_CORE_VNNI"; "" when neither is set (no cap). oneDNN reads it once, at start.
std::string onednn_isa_cap();
// LibTorch 1.13 runs bf16 convolutions and matrix products in oneDNN only on CPUs with AVX-512
// (BW, VL, DQ; native bf16 arithmetic needs AVX512-BF16 or AMX), and only when oneDNN is not
// capped below AVX-512 (onednn_isa_cap: under ONEDNN_MAX_CPU_ISA=AVX2 a bf16 convolution fails
// with "could not create a primitive descriptor iterator"); elsewhere they fall back to
// reference kernels tens of times slower than fp32 (a paper-size frame: minutes).
bool cpu_has_bf16_kernels();
// Whether this CPU computes in bf16 natively (AVX512-BF16 or AMX-BF16) and oneDNN may use it,
// not merely through AVX-512 conversions: where bf16 is faster than fp32 (infer/precision.h).
bool cpu_has_native_bf16();
// "AMD EPYC (avx2, fma, avx512f, avx512_bf16)": the model name and the vector extensions
// present among those that decide LibTorch's speed (Linux /proc/cpuinfo; "" elsewhere).
std::string cpu_description();
// Whether /proc/cpuinfo lists `flag` (e.g. "avx512_vnni", "avx512_bf16"); false elsewhere.
bool cpu_has_flag(const std::string& flag);
// AVX-512 F and BW: what toi's own AVX-512 kernels of floats and bytes need at the least.
bool cpu_has_avx512bw();

}  // namespace toi::model
