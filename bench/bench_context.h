#pragma once
// Context every benchmark's JSON carries: the build's commit and the CPU it ran on.
// Needs the generated toi_build_commit.h (toi_use_build_commit in bench/CMakeLists.txt).
#include <benchmark/benchmark.h>

#include <string>
#include <utility>
#include <vector>

#include "core/process.h"
#include "toi_build_commit.h"

namespace toi::bench {

// Adds "commit" and "cpu" to the benchmark context.
inline void add_build_context() {
  benchmark::AddCustomContext("commit", TOI_BUILD_COMMIT);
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
