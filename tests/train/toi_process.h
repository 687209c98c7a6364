#pragma once
// Runs the real `toi` binary (TOI_BINARY) in a child process, for the process-level tests.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

namespace toi::test {

// Runs toi with `args` and extra environment entries `env`; its stdout goes to `stdout_path`
// (empty: inherited). Returns the wait status.
inline int run_toi(const std::vector<std::string>& args, const std::vector<std::string>& env = {},
                   const std::string& stdout_path = "") {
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
    if (!stdout_path.empty()) {
      const int out = open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, STDOUT_FILENO);
    }
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

}  // namespace toi::test
