#include "track/seqinfo.h"

#include <filesystem>

#include "core/error.h"
#include "core/text.h"

namespace toi::track {

std::optional<std::string> seqinfo_beside(const std::string& sequence_file) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::absolute(fs::path(sequence_file)).lexically_normal().parent_path();
  const fs::path ini = folder.parent_path() / "seqinfo.ini";
  std::error_code ec;
  if (!fs::is_regular_file(ini, ec)) return std::nullopt;
  return ini.string();
}

double parse_seqinfo_fps(const std::string& text, const std::string& origin) {
  for (const TextLine& line : split_lines(text)) {
    const std::string_view t = line.text;
    const size_t eq = t.find('=');
    if (eq == std::string_view::npos) continue;
    std::string_view key = t.substr(0, eq), value = t.substr(eq + 1);
    auto trim = [](std::string_view s) {
      while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
      while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
      return s;
    };
    if (trim(key) != "frameRate") continue;
    const double fps = parse_double(trim(value), origin, line.number, "frameRate");
    if (!(fps > 0)) throw Error(origin, line.number, "frameRate must be > 0");
    return fps;
  }
  throw Error(origin, 0, "no frameRate= line");
}

}  // namespace toi::track
