#pragma once
// Corruption sweeps of the reliability tests: every reader given a truncated or bit-flipped copy
// of a good file must either throw toi::Error naming the file or return exactly what the good
// file gives (a flip in a byte the format ignores); a crash, another exception type or a
// different result (silent garbage) fails the test.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "core/error.h"

namespace toi::test {

// Sends stderr to /dev/null while alive (libpng reports every corrupt chunk there).
class QuietStderr {
 public:
  QuietStderr() : saved_(::dup(STDERR_FILENO)) {
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, STDERR_FILENO);
      ::close(null);
    }
  }
  ~QuietStderr() {
    if (saved_ >= 0) {
      ::dup2(saved_, STDERR_FILENO);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_;
};

// Prefix lengths: 0, every length up to 64, a grid of `steps` over the file, the last 64.
inline std::vector<size_t> truncation_lengths(size_t n, size_t steps = 48) {
  std::vector<size_t> out;
  for (size_t k = 0; k < std::min<size_t>(n, 64); ++k) out.push_back(k);
  for (size_t k = 1; k < steps; ++k) out.push_back(n * k / steps);
  for (size_t k = n > 64 ? n - 64 : 0; k < n; ++k) out.push_back(k);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Byte positions to flip a bit in: one per `stride` bytes over the whole file, and every `dense`
// bytes in the first and last `edge` bytes (headers, zip central directory, PNG IEND).
inline std::vector<size_t> flip_positions(size_t n, size_t stride = 1024, size_t edge = 512, size_t dense = 7) {
  std::vector<size_t> out;
  for (size_t p = 13; p < n; p += stride) out.push_back(p);
  for (size_t p = 0; p < std::min(n, edge); p += dense) out.push_back(p);
  for (size_t p = n > edge ? n - edge : 0; p < n; p += dense) out.push_back(p);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

struct SweepCounts {
  int variants = 0;
  int errors = 0;     // toi::Error naming the file
  int identical = 0;  // loaded, equal to the good file's result (an ignored byte)
};

// Writes each variant of `good` to `path`, runs `load_and_compare(path)` (true: the result equals
// the good file's; false: it differs); records a failure for anything but an error naming `path`
// or an equal result. `must_fail` variants (truncations of a format without slack) must error.
inline void expect_error_or_identical(const std::string& path, const std::string& variant_name,
                                      const std::string& bytes, const std::function<bool(const std::string&)>& load_and_compare,
                                      SweepCounts& counts, bool must_fail = false) {
  // A new file each time: truncating or renaming over a file makes ext4 flush it (auto_da_alloc).
  std::remove(path.c_str());
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
  ++counts.variants;
  try {
    const bool same = load_and_compare(path);
    if (same && !must_fail) {
      ++counts.identical;
      return;
    }
    ADD_FAILURE() << path << " " << variant_name << ": "
                  << (same ? "loaded without an error (expected one)" : "loaded to a different result (silent garbage)");
  } catch (const Error& e) {
    ++counts.errors;
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos)
        << variant_name << ": the error does not name the file: " << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << " " << variant_name << ": exception other than toi::Error: " << e.what();
  }
}

// Runs the truncation and bit-flip sweeps of `good` through `load_and_compare`. Truncations
// (flips) must all fail when `truncation_must_fail` (`flip_must_fail`): formats whose every byte
// is covered by a checksum.
inline SweepCounts sweep(const std::string& path, const std::string& good,
                         const std::function<bool(const std::string&)>& load_and_compare,
                         bool truncation_must_fail, bool flip_must_fail = false, size_t stride = 1024) {
  SweepCounts counts;
  for (size_t n : truncation_lengths(good.size()))
    expect_error_or_identical(path, "truncated to " + std::to_string(n) + " of " + std::to_string(good.size()) + " bytes",
                              good.substr(0, n), load_and_compare, counts, truncation_must_fail);
  int k = 0;
  for (size_t p : flip_positions(good.size(), stride)) {
    std::string bad = good;
    const int bit = k++ % 8;
    bad[p] = static_cast<char>(bad[p] ^ (1 << bit));
    expect_error_or_identical(path, "bit " + std::to_string(bit) + " of byte " + std::to_string(p) + " flipped", bad,
                              load_and_compare, counts, flip_must_fail);
  }
  return counts;
}

}  // namespace toi::test
