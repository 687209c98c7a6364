#pragma once
// Context every benchmark's JSON carries: the build's commit and the CPU it ran on.
// Needs TOI_SOURCE_DIR defined by the build (bench/CMakeLists.txt).
#include <benchmark/benchmark.h>

#include <string>

#include "core/process.h"

namespace toi::bench {

// Adds "commit" and "cpu" to the benchmark context.
inline void add_build_context() {
  benchmark::AddCustomContext("commit", command_output("git -C " TOI_SOURCE_DIR " rev-parse --short HEAD 2>/dev/null"));
  benchmark::AddCustomContext("cpu", command_output("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2"));
}

}  // namespace toi::bench
