#pragma once
// The check of the prepared-cache reader (src/prep), shared by fuzz_manifest and the regression
// tests; kept apart from checks.h so that the other targets do not link OpenCV.
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "checks.h"
#include "core/fs.h"
#include "prep/cache.h"

namespace toi::fuzz {

// Separates the two files of one input: manifest.json, then (optional) drive 0001's lanes.json.
constexpr std::string_view kLanesSeparator = "\n--0001/lanes.json--\n";
// Replaced in the manifest by the content hash of the lanes part, so that inputs reach the lanes
// parser past the reader's hash check (a mutated placeholder exercises the mismatch).
constexpr std::string_view kLanesHashPlaceholder = "@LANES_HASH@";

inline void write_bytes(const std::filesystem::path& path, std::string_view bytes) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
}

// Writes the input as the cache folder `dir` (manifest.json [+ 0001/lanes.json]), then opens it
// (PreparedCache::open, every accessor) and verifies it (check_cache): toi::Error naming a file
// of `dir`, or a cache whose lanes are finite.
inline void check_manifest(std::string_view input, const std::string& dir) {
  namespace fs = std::filesystem;
  const size_t cut = input.find(kLanesSeparator);
  std::string manifest(input.substr(0, cut));
  if (cut != std::string_view::npos)
    for (size_t at; (at = manifest.find(kLanesHashPlaceholder)) != std::string::npos;)
      manifest.replace(at, kLanesHashPlaceholder.size(),
                       fnv1a_hex(input.substr(cut + kLanesSeparator.size())));
  write_bytes(fs::path(dir) / "manifest.json", manifest);
  const fs::path lanes = fs::path(dir) / "0001" / "lanes.json";
  std::error_code ec;
  if (cut == std::string_view::npos) fs::remove(lanes, ec);
  else write_bytes(lanes, input.substr(cut + kLanesSeparator.size()));
  rows_or_error(dir, [&] {
    prep::PreparedCache cache = prep::PreparedCache::open(dir);
    for (const auto& drive : cache.drives()) {
      for (int frame : cache.frames(drive)) {
        check(cache.has_frame(drive, frame), "cache: a listed frame is has_frame()");
        try {
          const prep::FrameLanes& l = cache.lanes(drive, frame);
          for (float v : l.points) check(is_finite(v), "cache: lanes are finite");
          for (const auto& line : l.polylines)
            for (const auto& p : line) check(is_finite(p.x) && is_finite(p.y), "cache: polylines are finite");
        } catch (const toi::Error&) {  // a frame without lanes: an error naming lanes.json, fine
        }
      }
    }
  });
  rows_or_error(dir, [&] { prep::check_cache(dir); });
}

}  // namespace toi::fuzz
