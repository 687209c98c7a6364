#pragma once
// Fault injection helpers of the reliability tests: a tiny tmpfs (a full disk), a file-size limit
// in a child process (a full disk without mounting), and killing a child while it writes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_util.h"

namespace toi::test {

// A tmpfs of `bytes` mounted on a fresh folder (needs root / CAP_SYS_ADMIN); unmounted at the
// end. When mounting is not permitted, ok() is false and reason() says why (tests GTEST_SKIP).
class SmallTmpfs {
 public:
  explicit SmallTmpfs(size_t bytes) {
    std::string options = "size=" + std::to_string(bytes) + ",mode=0700";
    if (::mount("tmpfs", dir_.str().c_str(), "tmpfs", MS_NOSUID | MS_NODEV, options.c_str()) == 0) {
      mounted_ = true;
    } else {
      reason_ = std::string("cannot mount a ") + std::to_string(bytes / 1024) + " KiB tmpfs on " +
                dir_.str() + " (" + std::strerror(errno) +
                "): the full-disk test needs root or CAP_SYS_ADMIN; skipping it";
    }
  }
  ~SmallTmpfs() {
    if (mounted_) ::umount2(dir_.str().c_str(), MNT_DETACH);
  }
  // Grows (or shrinks) the mounted tmpfs in place (mount -o remount,size=...): "the next run,
  // with space". Throws std::runtime_error when remounting fails.
  void resize(size_t bytes) {
    std::string options = "size=" + std::to_string(bytes) + ",mode=0700";
    if (::mount("tmpfs", dir_.str().c_str(), "tmpfs", MS_REMOUNT | MS_NOSUID | MS_NODEV, options.c_str()) != 0)
      throw std::runtime_error("cannot remount " + dir_.str() + " with " + options + ": " + std::strerror(errno));
  }
  bool ok() const { return mounted_; }
  const std::string& reason() const { return reason_; }
  std::string str() const { return dir_.str(); }
  std::string operator/(const std::string& rel) const { return dir_ / rel; }

 private:
  TempDir dir_;
  bool mounted_ = false;
  std::string reason_;
};

// Every regular file under `dir` (recursive), relative to it, sorted.
inline std::vector<std::string> list_files(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(std::filesystem::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

// Files under `dir` whose name marks an interrupted atomic write (NAME.tmp.PID, NAME.tmp.mp4).
inline std::vector<std::string> leftover_temporaries(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& f : list_files(dir))
    if (f.find(".tmp.") != std::string::npos) out.push_back(f);
  return out;
}

// Names of the entries of a folder, sorted.
inline std::vector<std::string> list_dir(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Result of a function run in a forked child.
struct ChildResult {
  bool exited = false;   // exited normally (else killed by a signal)
  int exit_code = -1;
  int signal = 0;
  std::string message;   // what the child wrote to its message pipe
};

// Runs `body` in a forked child whose writes beyond `max_file_bytes` fail (RLIMIT_FSIZE, EFBIG:
// what a full disk looks like to write()). `body` returns the child's exit code and may write a
// message (e.g. the caught error) to `message`.
inline ChildResult run_with_file_size_limit(size_t max_file_bytes,
                                            const std::function<int(std::string& message)>& body) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
  pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    ::signal(SIGXFSZ, SIG_IGN);  // write() then fails with EFBIG instead of killing the child
    rlimit limit{max_file_bytes, max_file_bytes};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::string message;
    int code = 99;
    try {
      code = body(message);
    } catch (const std::exception& e) {
      message = std::string("uncaught exception: ") + e.what();
    }
    ssize_t unused = ::write(fds[1], message.data(), message.size());
    (void)unused;
    ::_exit(code);
  }
  ::close(fds[1]);
  ChildResult result;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) result.message.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  result.exited = WIFEXITED(status);
  result.exit_code = result.exited ? WEXITSTATUS(status) : -1;
  result.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return result;
}

// What the parent saw when it killed a writing child.
struct KillResult {
  bool killed_while_incomplete = false;  // a temporary beside the target was still growing
  bool child_finished_first = false;     // the child completed before the kill
};

// Forks a child running `write` (which writes `full_bytes` bytes to `target` somehow), waits
// until a new file other than `target` appears in target's folder holding 0 < size < full_bytes
// bytes (the write is under way), then SIGKILLs the child. Gives up waiting after `timeout`.
inline KillResult kill_while_writing(const std::string& target, size_t full_bytes,
                                     const std::function<void()>& write,
                                     std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::path(target).parent_path();
  const std::vector<std::string> before = list_dir(folder.string());
  pid_t pid = ::fork();
  if (pid == 0) {
    try {
      write();
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(0);
  }
  KillResult result;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      result.child_finished_first = true;
      return result;
    }
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
      const std::string name = e.path().filename().string();
      if (std::find(before.begin(), before.end(), name) != before.end()) continue;
      struct stat st {};
      if (::stat(e.path().c_str(), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0 &&
          static_cast<size_t>(st.st_size) < full_bytes) {
        result.killed_while_incomplete = true;
        break;
      }
    }
    if (result.killed_while_incomplete) break;
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return result;
}

}  // namespace toi::test
