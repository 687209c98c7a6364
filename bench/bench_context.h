#pragma once
// Context every benchmark's JSON carries: the build's commit and the CPU it ran on.
// Needs TOI_SOURCE_DIR defined by the build (bench/CMakeLists.txt).
#include <benchmark/benchmark.h>

#include <string>
#include <utility>
#include <vector>

#include "core/process.h"

namespace toi::bench {

// Adds "commit" and "cpu" to the benchmark context.
inline void add_build_context() {
  benchmark::AddCustomContext("commit", command_output("git -C " TOI_SOURCE_DIR " rev-parse --short HEAD 2>/dev/null"));
  benchmark::AddCustomContext("cpu", command_output("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2"));
}

// The main of a benchmark program: Google Benchmark's flags (an unknown one is an error), the
// build context plus `context`, every registered benchmark. Returns the exit code.
inline int run_benchmarks(int argc, char** argv, const std::vector<std::pair<std::string, std::string>>& context = {}) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  add_build_context();
  for (const auto& [key, value] : context) benchmark::AddCustomContext(key, value);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace toi::bench
