#include "core/text.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace toi {
namespace {
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
}  // namespace

std::vector<TextLine> split_lines(std::string_view text) {
  std::vector<TextLine> lines;
  long number = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    ++number;
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    bool blank = true;
    for (char c : line) {
      if (!is_space(c)) {
        blank = false;
        break;
      }
    }
    if (!blank) lines.push_back({number, line});
    if (end == text.size()) break;
    pos = end + 1;
  }
  return lines;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

long parse_int(std::string_view field, const std::string& file, long line, const char* what) {
  std::string s(field);
  errno = 0;
  char* end = nullptr;
  long value = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) {
    // Accept integral floats such as "12.0" (some tools write them), nothing else.
    char* dend = nullptr;
    double d = std::strtod(s.c_str(), &dend);
    if (!s.empty() && dend == s.c_str() + s.size() && std::isfinite(d) && d == std::floor(d) &&
        std::fabs(d) < 1e15) {
      return static_cast<long>(d);
    }
    throw Error(file, line, std::string("expected an integer for ") + what + ", got '" + s + "'");
  }
  return value;
}

double parse_double(std::string_view field, const std::string& file, long line, const char* what) {
  std::string s(field);
  errno = 0;
  char* end = nullptr;
  double value = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) {
    throw Error(file, line, std::string("expected a number for ") + what + ", got '" + s + "'");
  }
  if (!std::isfinite(value)) {
    throw Error(file, line, std::string("expected a finite number for ") + what + ", got '" + s + "'");
  }
  return value;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, 0, "cannot open file for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path, 0, "read error");
  return ss.str();
}

}  // namespace toi
