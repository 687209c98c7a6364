#pragma once
// Output of a shell command, for the provenance fields of benchmark reports (commit, CPU).
#include <string>

namespace toi {

// Standard output of `command` run by the shell, trailing spaces and newlines removed; "" when it
// cannot be started or prints nothing.
std::string command_output(const std::string& command);

}  // namespace toi
