#pragma once
// Runs the real `toi` binary (TOI_BINARY) in a child process, for the process-level tests.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

namespace toi::test {

// Starts toi with `args` and extra environment entries `env` (they win over the inherited ones);
// its stdout / stderr go to `stdout_path` / `stderr_path` (empty: inherited). Returns the pid.
inline pid_t spawn_toi(const std::vector<std::string>& args, const std::vector<std::string>& env = {},
                       const std::string& stdout_path = "", const std::string& stderr_path = "") {
  std::vector<std::string> argv_s = {TOI_BINARY};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s = env;
  for (char** e = environ; *e; ++e) env_s.emplace_back(*e);
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    auto redirect = [](const std::string& path, int fd) {
      if (path.empty()) return;
      const int out = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, fd);
    };
    redirect(stdout_path, STDOUT_FILENO);
    redirect(stderr_path, STDERR_FILENO);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  return pid;
}

// Waits for a spawned toi; returns the wait status.
inline int wait_toi(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

// Runs toi to the end (see spawn_toi); returns the wait status.
inline int run_toi(const std::vector<std::string>& args, const std::vector<std::string>& env = {},
                   const std::string& stdout_path = "", const std::string& stderr_path = "") {
  return wait_toi(spawn_toi(args, env, stdout_path, stderr_path));
}

}  // namespace toi::test
