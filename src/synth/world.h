#pragma once
// The static world: a Manhattan grid of straight roads (east-west roads at y = const, north-south
// roads at x = const), each with 1-2 lanes per direction, a shoulder / parking strip, curbs and
// sidewalks; city blocks between the roads hold buildings or parks. Right-hand traffic.
// World frame: x east, y north, z up, metres; heading 0 = east, counter-clockwise.
// Paths: arc-length sampled centre lines that vehicles, cyclists and pedestrians follow.
#include <cstdint>
#include <vector>

#include "synth/labels.h"

namespace toi::synth {

enum class Axis : int8_t { kEastWest = 0, kNorthSouth = 1 };

// Cross-section of one grid road (the same along its whole length).
struct RoadSpec {
  int lanes = 1;           // lanes per direction (1 or 2)
  double lane_width = 3.5;
  double shoulder = 2.3;   // parking strip / shoulder beyond the edge line (road surface)
  double sidewalk = 3.0;
  double carriageway_half() const { return lanes * lane_width + shoulder; }
  double outer_half() const { return carriageway_half() + sidewalk; }
};

// A lane of a road: which road, which direction (+1 = increasing x or y), which lane
// (0 = next to the centre line; -2 = the shoulder; -1 = none, e.g. sidewalks).
struct RoadRef {
  Axis axis = Axis::kEastWest;
  int index = -1;  // -1: not on a road
  int dir = 0;
  int lane = -1;
  bool same_road(const RoadRef& o) const { return index >= 0 && axis == o.axis && index == o.index; }
};

// What the ground is at a point (before colour).
struct GroundInfo {
  uint8_t semantic = 0;  // Cityscapes train id: 0 road, 1 sidewalk, 9 terrain
  uint8_t kind = 0;      // 0 asphalt, 1 sidewalk, 2 curb, 3 grass
  float paint = 0;       // 0..1 coverage by white paint
  double along = 0, across = 0;  // surface coordinates (sidewalk tiles)
};

// First building / tree wall a horizontal ray meets.
struct WallHit {
  bool hit = false;
  double t = 0;          // ray parameter (the ray is origin + t * dir; dir unnormalised)
  int normal_axis = 0;   // 0: wall faces +-x, 1: faces +-y
  int normal_sign = 1;
  double s = 0;          // coordinate along the wall (m)
  double height = 0;     // wall height at s (m)
  bool vegetation = false;
  uint64_t facade = 0;   // identifies the building (colour, windows)
};

class City {
 public:
  // A grid covering [-extent, extent]^2 metres around the origin.
  City(uint64_t seed, double extent);

  const std::vector<double>& lines(Axis axis) const { return lines_[int(axis)]; }
  const RoadSpec& spec(Axis axis, int index) const { return specs_[int(axis)][index]; }
  int nearest_road(Axis axis, double coordinate) const;      // index of the nearest line
  int segment_of(Axis axis, double along) const;             // crossing-line interval index
  Marking centre_marking(Axis axis, int index, double along) const;  // per block segment
  bool parking(Axis axis, int index, double along, int side) const;  // side +1 left of +dir
  bool is_park(int cell_x, int cell_y) const;

  // Cross coordinate (y for east-west roads, x for north-south) of a lane centre.
  double lane_cross(const RoadRef& lane) const;
  // Heading of travel on a road in direction dir.
  static double heading_of(Axis axis, int dir);
  // +1 when the right-hand side of travel is towards increasing cross coordinate.
  static int right_sign(Axis axis, int dir) { return axis == Axis::kEastWest ? -dir : dir; }

  // Ground at (x, y); footprint = pixel size on the ground (m), for anti-aliased paint.
  GroundInfo ground(double x, double y, double footprint) const;
  // Nearest wall along origin + t * dir, t in (0, t_max].
  WallHit cast(double ox, double oy, double dx, double dy, double t_max) const;

  uint64_t seed() const { return seed_; }

 private:
  struct Rect {
    double x0, x1, y0, y1;
  };
  Rect block_rect(int cell_x, int cell_y) const;
  float paint_of_road(Axis axis, int index, double across, double along, double footprint) const;
  uint64_t seed_;
  std::vector<double> lines_[2];
  std::vector<RoadSpec> specs_[2];
};

// A centre line sampled every kStep metres of arc length; extrapolated straight beyond its ends.
struct PathSample {
  double x = 0, y = 0, heading = 0, kappa = 0;  // kappa: curvature (1/m, + = left)
  RoadRef road;                                 // the lane the sample belongs to
};

struct Pose {
  double x = 0, y = 0, heading = 0, kappa = 0;
};

class Path {
 public:
  static constexpr double kStep = 0.25;
  Path(double x, double y, double heading, const RoadRef& road);
  void append_straight(double length, const RoadRef& road);
  // Goes straight to (x, y), turning on the spot first (pedestrian corners).
  void append_line_to(double x, double y, const RoadRef& road);
  // A 90 degree turn (sign +1 left, -1 right) of radius `radius` with clothoid ends of
  // `transition` metres; the first half belongs to `from`, the second to `to`.
  void append_turn(int sign, double radius, double transition, const RoadRef& from, const RoadRef& to);
  // Displacement (forward, left) of such a turn, without appending it.
  static std::pair<double, double> turn_displacement(double radius, double transition);

  double length() const { return (samples_.size() - 1) * kStep; }
  Pose at(double s) const;
  const PathSample& sample(double s) const;  // nearest sample (clamped)
  const PathSample& back() const { return samples_.back(); }

 private:
  std::vector<PathSample> samples_;
};

}  // namespace toi::synth
