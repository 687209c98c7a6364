#pragma once
// toi::Error: the one exception type of the project. It names the file, the line (0 = whole
// file) and what was expected, so that a person can act on it.
#include <stdexcept>
#include <string>

namespace toi {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  // "FILE:LINE: what (expected ...)"; line 0 omits the line.
  Error(const std::string& file, long line, const std::string& what)
      : std::runtime_error(format(file, line, what)), file_(file), line_(line) {}

  const std::string& file() const { return file_; }
  long line() const { return line_; }

 private:
  static std::string format(const std::string& file, long line, const std::string& what) {
    std::string out = file;
    if (line > 0) out += ":" + std::to_string(line);
    return out + ": " + what;
  }
  std::string file_;
  long line_ = 0;
};

}  // namespace toi
