#pragma once
// The prepared-input cache written by `toi prepare` and read by training and inference without
// knowing its layout (docs/prepare.md describes the layout and every convention):
//   CACHE/manifest.json                      sources, methods, parameters, hash of every file
//   CACHE/config.yaml                        the resolved experiment config of the run
//   CACHE/XXXX/rgb/%010d.png                 V: frame resized to input_size^2 (RGB)
//   CACHE/XXXX/flow/%010d.png                M: flow t-1 -> t, HSV wheel as RGB (frame 0: zero)
//   CACHE/XXXX/semantic/%010d.png            G: Cityscapes palette image (annotated frames only)
//   CACHE/XXXX/lanes.json                    L: per frame, the 4 x 10 x 2 tensor + polylines
// Images come back as cv::Mat [input_size, input_size] CV_8UC3 in RGB channel order.
#include <array>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace toi::prep {

constexpr int kMaxLanes = 4;      // lanes kept per frame, ordered by x at the bottom row
constexpr int kLaneRows = 10;     // fixed image rows each lane is sampled at
constexpr int kLaneValues = kMaxLanes * kLaneRows * 2;  // 80 = the paper's Linear(20x4, 256)

// L of one frame in the model's fixed form (DESIGN.md "Lanes L").
struct FrameLanes {
  // points: [4 lanes, 10 rows, 2] (x, y) normalised to [0, 1] of the frame (x / width,
  // y / height); lane l, row r at index (l * 10 + r) * 2. Lanes ordered by x at the bottom
  // (left to right); row 0 is the bottom row, row 9 the top (see lane_rows()). Missing lanes
  // are all zeros with valid[l] = false.
  std::array<float, kLaneValues> points{};
  std::array<bool, kMaxLanes> valid{};
  // The lanes as found, for drawing: each a polyline of (x, y) normalised to [0, 1], sorted
  // bottom to top (y decreasing), in the same order as `points` (polylines[l] is lane l).
  std::vector<std::vector<cv::Point2f>> polylines;
  int num_lanes() const;  // number of valid lanes
};

// What a cache was prepared from and with (manifest.json, "run" section).
struct CacheInfo {
  std::string toi_version;
  int input_size = 320;
  std::string flow_method;      // dis | farneback | tvl1
  std::string semantic_source;  // none | png:DIR | torchscript:FILE
  std::string lanes_source;     // detect | culane:DIR
  std::string raw_dir, annotations_dir;
};

// Read-only view of a prepared cache. Thread-safe (no mutable state after open()).
class PreparedCache {
 public:
  // Reads CACHE/manifest.json and every drive's lanes.json; throws toi::Error(dir/manifest.json,
  // 0, ...) when the manifest is missing or malformed. Every file read (lanes.json here, each PNG
  // by rgb() / flow() / semantic()) is checked against its content hash in the manifest: a
  // truncated or changed file, or one the manifest does not record, is a toi::Error naming it
  // (never silently different inputs). check_cache() verifies the whole cache at once.
  static PreparedCache open(const std::string& dir);

  const CacheInfo& info() const { return info_; }
  const std::string& dir() const { return dir_; }
  std::vector<std::string> drives() const;                 // sorted drive ids
  std::vector<int> frames(const std::string& drive) const; // frames with rgb+flow, sorted
  bool has_frame(const std::string& drive, int frame) const;
  bool has_semantic() const { return info_.semantic_source != "none"; }

  // V: [S, S] CV_8UC3 RGB. Throws toi::Error naming the file when it is not in the cache.
  cv::Mat rgb(const std::string& drive, int frame) const;
  // M: flow of frame-1 -> frame as the HSV-wheel image, [S, S] CV_8UC3 RGB.
  cv::Mat flow(const std::string& drive, int frame) const;
  // G: Cityscapes-palette image of an annotated frame, [S, S] CV_8UC3 RGB. Throws toi::Error
  // when the cache was prepared with `--semantic none` (never a silent zero).
  cv::Mat semantic(const std::string& drive, int frame) const;
  // L of a prepared frame. Throws toi::Error when the frame is not in the cache.
  const FrameLanes& lanes(const std::string& drive, int frame) const;

  // Path of an entry, e.g. path("0001", "rgb", 5) = DIR/0001/rgb/0000000005.png.
  std::string path(const std::string& drive, const std::string& kind, int frame) const;

 private:
  // The bytes of DIR/rel after checking them against the manifest's content hash.
  std::string verified_bytes(const std::string& rel) const;
  cv::Mat verified_png(const std::string& rel) const;

  std::string dir_;
  CacheInfo info_;
  std::map<std::string, std::string> hashes_;               // relative path -> content hash
  std::map<std::string, std::map<int, FrameLanes>> lanes_;  // drive -> frame -> L
  std::map<std::string, std::vector<int>> frames_;          // drive -> prepared frames
  std::map<std::string, std::vector<int>> semantic_frames_; // drive -> annotated frames
};

// One problem found by check_cache(): what, and which file.
struct CacheProblem {
  std::string path;     // relative to the cache folder
  std::string problem;  // "missing", "stale (content hash differs)", "not in manifest", ...
};

// Verifies every entry of the manifest against the files on disk (existence and content hash)
// and that every frame a clip needs is present. Empty result = the cache is whole.
std::vector<CacheProblem> check_cache(const std::string& dir);

}  // namespace toi::prep
