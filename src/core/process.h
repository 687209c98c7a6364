#pragma once
// Process-level helpers: the output of a shell command (provenance fields of benchmark reports:
// commit, CPU), and the allocator setting of the inference and training processes.
#include <string>

namespace toi {

// Standard output of `command` run by the shell, trailing spaces and newlines removed; "" when it
// cannot be started or prints nothing.
std::string command_output(const std::string& command);

// Keeps freed memory in the process instead of returning it to the system (glibc: the heap is
// never trimmed, blocks up to 32 MB come from the heap rather than fresh mmap pages). LibTorch
// allocates and frees MB-sized activations at every layer; with glibc's defaults each of them
// can come back as fresh pages that fault on first touch, which measured here cost the
// paper-size heads 40 % of their time (docs/inference.md). The resident size stays at its peak.
// No-op where the C library is not glibc. Returns whether the setting was applied.
bool keep_freed_memory();

}  // namespace toi
