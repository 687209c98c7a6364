#include "synth/world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "synth/random.h"

namespace toi::synth {
namespace {

constexpr uint64_t kSaltSpec = 11, kSaltMarking = 12, kSaltParking = 13, kSaltPark = 14,
                   kSaltFacade = 15, kSaltHeight = 16, kSaltTrees = 17, kSaltSetback = 18;

// Fraction of the pixel footprint [e - fp/2, e + fp/2] covered by the band [-half, half].
inline float band_coverage(double e, double half, double fp) {
  fp = std::max(fp, 0.005);
  const double lo = std::max(e - 0.5 * fp, -half), hi = std::min(e + 0.5 * fp, half);
  return hi > lo ? static_cast<float>(std::min(1.0, (hi - lo) / fp)) : 0.0f;
}

inline bool dash_on(double along) {
  double m = std::fmod(along, 9.0);
  if (m < 0) m += 9.0;
  return m < 3.0;  // 3 m line, 6 m gap
}

// Curvature of a 90 degree turn at arc length s (clothoid in, arc, clothoid out).
struct TurnShape {
  double kappa, transition, arc, total;
  TurnShape(double radius, double transition_len) {
    kappa = 1.0 / radius;
    transition = transition_len;
    arc = M_PI / 2 / kappa - transition;
    if (arc < 0) {
      transition = M_PI / 2 / kappa;
      arc = 0;
    }
    total = 2 * transition + arc;
  }
  double at(double s) const {
    if (s < transition) return kappa * s / transition;
    if (s < transition + arc) return kappa;
    return kappa * std::max(0.0, total - s) / transition;
  }
};

// Integrates a turn from the origin heading 0; calls f(x, y, heading, kappa, s) per step.
template <class F>
void integrate_turn(int sign, double radius, double transition, F&& f) {
  const TurnShape shape(radius, transition);
  const int steps = static_cast<int>(std::round(shape.total / Path::kStep));
  const double ds = Path::kStep;
  double x = 0, y = 0, h = 0;
  for (int i = 1; i <= steps; ++i) {
    const double s_mid = (i - 0.5) * ds;
    const double k = sign * shape.at(s_mid);
    const double h_mid = h + 0.5 * k * ds;
    x += std::cos(h_mid) * ds;
    y += std::sin(h_mid) * ds;
    h += k * ds;
    if (i == steps) h = sign * M_PI / 2;
    f(x, y, h, sign * shape.at(i * ds), i * ds, shape.total);
  }
}

}  // namespace

City::City(uint64_t seed, double extent) : seed_(seed) {
  Rng rng(hash3(seed, kSaltSpec));
  for (int a = 0; a < 2; ++a) {
    double p = -extent - rng.uniform(0, 60);
    while (p < extent + 200) {
      lines_[a].push_back(p);
      RoadSpec s;
      s.lanes = rng.chance(0.55) ? 1 : 2;
      s.lane_width = rng.uniform(3.2, 3.6);
      s.shoulder = rng.chance(0.75) ? rng.uniform(2.1, 2.5) : rng.uniform(0.4, 0.8);
      s.sidewalk = rng.uniform(2.5, 4.5);
      specs_[a].push_back(s);
      p += rng.uniform(75, 150);
    }
  }
}

int City::nearest_road(Axis axis, double c) const {
  const auto& l = lines_[int(axis)];
  auto it = std::lower_bound(l.begin(), l.end(), c);
  if (it == l.end()) return static_cast<int>(l.size()) - 1;
  if (it == l.begin()) return 0;
  return (c - *(it - 1) < *it - c) ? static_cast<int>(it - l.begin()) - 1 : static_cast<int>(it - l.begin());
}

int City::segment_of(Axis axis, double along) const {
  const auto& l = lines_[1 - int(axis)];  // the crossing roads cut this road into segments
  return static_cast<int>(std::upper_bound(l.begin(), l.end(), along) - l.begin()) - 1;
}

Marking City::centre_marking(Axis axis, int index, double along) const {
  const int seg = segment_of(axis, along);
  const double u = unit(hash3(seed_ ^ kSaltMarking, uint64_t(int(axis)) * 100003 + uint64_t(index),
                              uint64_t(int64_t(seg))));
  // none, dashed, solid, double solid
  static const double one_lane[4] = {0.30, 0.25, 0.35, 0.10};
  static const double two_lanes[4] = {0.15, 0.15, 0.30, 0.40};
  const double* w = spec(axis, index).lanes == 1 ? one_lane : two_lanes;
  double acc = 0;
  for (int i = 0; i < 4; ++i) {
    acc += w[i];
    if (u < acc) return static_cast<Marking>(i);
  }
  return Marking::kDoubleSolid;
}

bool City::parking(Axis axis, int index, double along, int side) const {
  if (spec(axis, index).shoulder < 2.0) return false;
  const int seg = segment_of(axis, along);
  return unit(hash3(seed_ ^ kSaltParking, uint64_t(int(axis)) * 100003 + uint64_t(index),
                    uint64_t(int64_t(seg)) * 2 + (side > 0 ? 1 : 0))) < 0.7;
}

bool City::is_park(int cx, int cy) const {
  return unit(hash3(seed_ ^ kSaltPark, uint64_t(int64_t(cx)), uint64_t(int64_t(cy)))) < 0.25;
}

double City::lane_cross(const RoadRef& r) const {
  const RoadSpec& s = spec(r.axis, r.index);
  const double line = lines_[int(r.axis)][r.index];
  const int side = right_sign(r.axis, r.dir);
  if (r.lane == -2) return line + side * (s.lanes * s.lane_width + 0.5 * s.shoulder);
  return line + side * (r.lane + 0.5) * s.lane_width;
}

double City::heading_of(Axis axis, int dir) {
  if (axis == Axis::kEastWest) return dir > 0 ? 0.0 : M_PI;
  return dir > 0 ? M_PI / 2 : -M_PI / 2;
}

float City::paint_of_road(Axis axis, int index, double c, double a, double fp) const {
  const RoadSpec& s = spec(axis, index);
  const double lanes_half = s.lanes * s.lane_width;
  float p = 0;
  switch (std::abs(c) < 0.4 ? centre_marking(axis, index, a) : Marking::kNone) {
    case Marking::kNone: break;
    case Marking::kDashed: p = dash_on(a) ? band_coverage(c, 0.075, fp) : 0.0f; break;
    case Marking::kSolid: p = band_coverage(c, 0.075, fp); break;
    case Marking::kDoubleSolid:
      p = std::max(band_coverage(c - 0.14, 0.06, fp), band_coverage(c + 0.14, 0.06, fp));
      break;
  }
  if (s.lanes == 2 && dash_on(a)) {
    p = std::max(p, band_coverage(std::abs(c) - s.lane_width, 0.06, fp));
  }
  p = std::max(p, band_coverage(std::abs(c) - lanes_half, 0.08, fp));  // edge lines
  return p;
}

GroundInfo City::ground(double x, double y, double fp) const {
  const int k = nearest_road(Axis::kEastWest, y);
  const int j = nearest_road(Axis::kNorthSouth, x);
  const double dy = y - lines_[0][k], dx = x - lines_[1][j];
  const RoadSpec& ew = specs_[0][k];
  const RoadSpec& ns = specs_[1][j];
  const double hwe = ew.carriageway_half(), hwn = ns.carriageway_half();
  const bool on_ew = std::abs(dy) < hwe, on_ns = std::abs(dx) < hwn;
  GroundInfo g;
  g.along = x;
  g.across = y;
  if (on_ew || on_ns) {
    g.semantic = 0;
    g.kind = 0;
    if (on_ew && on_ns) return g;  // inside the intersection: no paint
    // Distance beyond the crossing road's carriageway, and which road we are on.
    const bool ew_road = on_ew;
    const double dist = ew_road ? std::abs(dx) - hwn : std::abs(dy) - hwe;
    const double c = ew_road ? dy : dx, a = ew_road ? x : y;
    const RoadSpec& s = ew_road ? ew : ns;
    const double lanes_half = s.lanes * s.lane_width;
    if (std::abs(c) < lanes_half) {
      if (dist > 1.0 && dist < 4.0) {  // zebra crossing, stripes along the road
        double m = std::fmod(std::abs(c) + 0.25, 1.0);
        g.paint = fp >= 0.5 ? 0.5f : (m < 0.5 ? 1.0f : 0.0f);
        return g;
      }
      const bool approach = ew_road ? dx * dy > 0 : dx * dy < 0;
      if (dist > 4.6 && dist < 5.0 && approach) {  // stop line
        g.paint = 1.0f;
        return g;
      }
    }
    if (dist > 5.2) g.paint = paint_of_road(ew_road ? Axis::kEastWest : Axis::kNorthSouth,
                                            ew_road ? k : j, c, a, fp);
    return g;
  }
  const double ae = std::abs(dy) - hwe, an = std::abs(dx) - hwn;
  if (ae < ew.sidewalk || an < ns.sidewalk) {
    g.semantic = 1;
    const bool curb = (ae >= 0 && ae < 0.22) || (an >= 0 && an < 0.22);
    g.kind = curb ? 2 : 1;
    return g;
  }
  const int cx = static_cast<int>(std::upper_bound(lines_[1].begin(), lines_[1].end(), x) - lines_[1].begin()) - 1;
  const int cy = static_cast<int>(std::upper_bound(lines_[0].begin(), lines_[0].end(), y) - lines_[0].begin()) - 1;
  if (is_park(cx, cy)) {
    g.semantic = 9;
    g.kind = 3;
  } else {
    g.semantic = 1;
    g.kind = 1;
  }
  return g;
}

City::Rect City::block_rect(int cx, int cy) const {
  const double setback =
      is_park(cx, cy) ? 2.0 + 4.0 * unit(hash3(seed_ ^ kSaltSetback, uint64_t(int64_t(cx)), uint64_t(int64_t(cy))))
                      : 0.0;
  const auto& X = lines_[1];
  const auto& Y = lines_[0];
  return {X[cx] + specs_[1][cx].outer_half() + setback, X[cx + 1] - specs_[1][cx + 1].outer_half() - setback,
          Y[cy] + specs_[0][cy].outer_half() + setback, Y[cy + 1] - specs_[0][cy + 1].outer_half() - setback};
}

WallHit City::cast(double ox, double oy, double dx, double dy, double t_max) const {
  WallHit w;
  const auto& X = lines_[1];
  const auto& Y = lines_[0];
  int cx = static_cast<int>(std::upper_bound(X.begin(), X.end(), ox) - X.begin()) - 1;
  int cy = static_cast<int>(std::upper_bound(Y.begin(), Y.end(), oy) - Y.begin()) - 1;
  const double inf = std::numeric_limits<double>::infinity();
  for (int iter = 0; iter < 32; ++iter) {
    if (cx < 0 || cy < 0 || cx + 1 >= int(X.size()) || cy + 1 >= int(Y.size())) return w;
    const Rect r = block_rect(cx, cy);
    double tx0 = -inf, tx1 = inf, ty0 = -inf, ty1 = inf;
    bool possible = true;
    if (dx != 0) {
      tx0 = (r.x0 - ox) / dx;
      tx1 = (r.x1 - ox) / dx;
      if (tx0 > tx1) std::swap(tx0, tx1);
    } else if (ox < r.x0 || ox > r.x1) {
      possible = false;
    }
    if (dy != 0) {
      ty0 = (r.y0 - oy) / dy;
      ty1 = (r.y1 - oy) / dy;
      if (ty0 > ty1) std::swap(ty0, ty1);
    } else if (oy < r.y0 || oy > r.y1) {
      possible = false;
    }
    const double t_in = std::max(tx0, ty0), t_out = std::min(tx1, ty1);
    if (possible && t_in <= t_out && t_in > 1e-6 && t_in <= t_max) {
      w.hit = true;
      w.t = t_in;
      const bool x_face = tx0 > ty0;
      w.normal_axis = x_face ? 0 : 1;
      w.normal_sign = x_face ? (dx > 0 ? -1 : 1) : (dy > 0 ? -1 : 1);
      w.s = x_face ? oy + t_in * dy : ox + t_in * dx;
      const uint64_t face = uint64_t(w.normal_axis * 2 + (w.normal_sign > 0 ? 1 : 0));
      const uint64_t cell = uint64_t(int64_t(cx)) * 7919 + uint64_t(int64_t(cy));
      if (is_park(cx, cy)) {
        w.vegetation = true;
        w.height = 7.5 + 2.5 * value_noise(w.s / 6.0, double(face), seed_ ^ kSaltTrees) +
                   1.0 * value_noise(w.s / 1.6, double(face) + 7, seed_ ^ kSaltTrees);
        w.facade = hash3(seed_, cell, face);
      } else {
        const double width = 9.0 + 14.0 * unit(hash3(seed_ ^ kSaltFacade, cell, face));
        const auto b = static_cast<int64_t>(std::floor(w.s / width));
        w.facade = hash3(seed_ ^ kSaltFacade, cell * 4 + face, uint64_t(b));
        w.height = 7.0 + 17.0 * unit(hash3(seed_ ^ kSaltHeight, w.facade));
      }
      return w;
    }
    const double nx = dx > 0 ? (X[cx + 1] - ox) / dx : dx < 0 ? (X[cx] - ox) / dx : inf;
    const double ny = dy > 0 ? (Y[cy + 1] - oy) / dy : dy < 0 ? (Y[cy] - oy) / dy : inf;
    if (std::min(nx, ny) > t_max) return w;
    if (nx < ny)
      cx += dx > 0 ? 1 : -1;
    else
      cy += dy > 0 ? 1 : -1;
  }
  return w;
}

// ---- Path ---------------------------------------------------------------------------------

Path::Path(double x, double y, double heading, const RoadRef& road) {
  PathSample s;
  s.x = x;
  s.y = y;
  s.heading = heading;
  s.road = road;
  samples_.push_back(s);
}

void Path::append_straight(double length, const RoadRef& road) {
  const int n = static_cast<int>(std::round(length / kStep));
  PathSample s = samples_.back();
  s.kappa = 0;
  s.road = road;
  const double cx = std::cos(s.heading) * kStep, cy = std::sin(s.heading) * kStep;
  const double x0 = s.x, y0 = s.y;
  for (int i = 1; i <= n; ++i) {
    s.x = x0 + cx * i;
    s.y = y0 + cy * i;
    samples_.push_back(s);
  }
}

void Path::append_line_to(double x, double y, const RoadRef& road) {
  PathSample& last = samples_.back();
  const double dx = x - last.x, dy = y - last.y;
  const double target = std::atan2(dy, dx);
  // keep headings continuous
  double h = target;
  while (h - last.heading > M_PI) h -= 2 * M_PI;
  while (h - last.heading < -M_PI) h += 2 * M_PI;
  last.heading = h;
  append_straight(std::hypot(dx, dy), road);
}

void Path::append_turn(int sign, double radius, double transition, const RoadRef& from, const RoadRef& to) {
  const PathSample start = samples_.back();
  const double c = std::cos(start.heading), s = std::sin(start.heading);
  integrate_turn(sign, radius, transition, [&](double x, double y, double h, double k, double at, double total) {
    PathSample p;
    p.x = start.x + c * x - s * y;
    p.y = start.y + s * x + c * y;
    p.heading = start.heading + h;
    p.kappa = k;
    p.road = at < 0.5 * total ? from : to;
    samples_.push_back(p);
  });
}

std::pair<double, double> Path::turn_displacement(double radius, double transition) {
  std::pair<double, double> d{0, 0};
  integrate_turn(1, radius, transition, [&](double x, double y, double, double, double, double) { d = {x, y}; });
  return d;
}

Pose Path::at(double s) const {
  const auto n = static_cast<double>(samples_.size() - 1);
  const double i = s / kStep;
  Pose p;
  if (i <= 0 || n == 0) {
    const PathSample& a = samples_.front();
    const double back = std::min(0.0, s);
    p = {a.x + std::cos(a.heading) * back, a.y + std::sin(a.heading) * back, a.heading, 0};
    return p;
  }
  if (i >= n) {
    const PathSample& b = samples_.back();
    const double over = s - n * kStep;
    return {b.x + std::cos(b.heading) * over, b.y + std::sin(b.heading) * over, b.heading, 0};
  }
  const auto i0 = static_cast<size_t>(i);
  const double t = i - double(i0);
  const PathSample& a = samples_[i0];
  const PathSample& b = samples_[i0 + 1];
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.heading + t * (b.heading - a.heading),
          a.kappa + t * (b.kappa - a.kappa)};
}

const PathSample& Path::sample(double s) const {
  const double i = std::round(s / kStep);
  if (i <= 0) return samples_.front();
  if (i >= double(samples_.size() - 1)) return samples_.back();
  return samples_[static_cast<size_t>(i)];
}

}  // namespace toi::synth
