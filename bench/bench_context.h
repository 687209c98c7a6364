#pragma once
// Context every benchmark's JSON carries: the build's commit and the CPU it ran on.
// Needs TOI_SOURCE_DIR defined by the build (bench/CMakeLists.txt).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

namespace toi::bench {

// Standard output of a shell command, trailing spaces and newlines removed ("" on failure).
inline std::string command_output(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[256];
    while (fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

// Adds "commit" and "cpu" to the benchmark context.
inline void add_build_context() {
  benchmark::AddCustomContext("commit", command_output("git -C " TOI_SOURCE_DIR " rev-parse --short HEAD 2>/dev/null"));
  benchmark::AddCustomContext("cpu", command_output("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2"));
}

}  // namespace toi::bench
