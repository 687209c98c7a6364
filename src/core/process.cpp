#include "core/process.h"

#include <cstdio>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace toi {

std::string command_output(const std::string& command) {
  std::string out;
  if (FILE* p = popen(command.c_str(), "r")) {
    char buf[256];
    while (fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

bool keep_freed_memory() {
#if defined(__GLIBC__)
  const bool trim = mallopt(M_TRIM_THRESHOLD, 2000000000) == 1;   // never give the heap top back
  const bool mmap = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1;  // glibc's largest heap block
  return trim && mmap;
#else
  return false;
#endif
}

}  // namespace toi
