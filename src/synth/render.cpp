#include "synth/render.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "synth/random.h"

namespace toi::synth {
namespace {

constexpr double kNearZ = 0.3;      // near clipping plane (m)
constexpr double kFarWall = 400.0;  // rays stop here (m)
constexpr int kShift = 4;           // sub-pixel bits of polygon vertices
const cv::Vec3d kSun = cv::normalize(cv::Vec3d(-0.45, -0.55, 0.70));  // towards the sun
const cv::Vec3f kHorizon(228, 214, 198), kZenith(205, 150, 95);      // BGR

inline float clamp01(float v) { return v < 0 ? 0 : v > 1 ? 1 : v; }
inline uint8_t to_u8(float v) { return static_cast<uint8_t>(v < 0 ? 0 : v > 255 ? 255 : v + 0.5f); }

// Asphalt, paint, sidewalk, grass colour at a ground point (BGR).
cv::Vec3f ground_colour(const GroundInfo& g, double x, double y, double fp, uint64_t salt) {
  const float fine = clamp01(static_cast<float>(1.6 - fp / 0.06));
  const float mid = clamp01(static_cast<float>(1.6 - fp / 0.2));
  switch (g.kind) {
    case 0: {  // asphalt
      float a = 94.0f + 8.0f * value_noise(x / 2.6, y / 2.6, salt) + 4.0f * value_noise(x / 11.0, y / 11.0, salt + 1) +
                7.0f * mid * value_noise(x / 0.18, y / 0.18, salt + 2) + 7.0f * fine * cell_noise(x / 0.05, y / 0.05, salt + 3);
      cv::Vec3f c(a + 3, a + 1, a - 2);
      if (g.paint > 0) {
        const float p = 208.0f + 8.0f * value_noise(x / 0.7, y / 0.7, salt + 4);
        c = c * (1 - g.paint) + cv::Vec3f(p - 4, p, p + 2) * g.paint;
      }
      return c;
    }
    case 1: {  // sidewalk tiles of 0.5 m
      float a = 148.0f + 5.0f * value_noise(x / 3.0, y / 3.0, salt + 5) + 5.0f * mid * cell_noise(x / 0.5, y / 0.5, salt + 6) +
                5.0f * fine * cell_noise(x / 0.04, y / 0.04, salt + 7);
      const double jx = std::abs(x / 0.5 - std::round(x / 0.5)) * 0.5, jy = std::abs(y / 0.5 - std::round(y / 0.5)) * 0.5;
      if (std::min(jx, jy) < 0.012) a -= 28.0f * mid;
      return {a + 2, a + 4, a + 6};
    }
    case 2: {  // curb
      const float a = 176.0f + 6.0f * value_noise(x / 0.8, y / 0.8, salt + 8);
      return {a, a + 1, a + 2};
    }
    default: {  // grass
      const float n = value_noise(x / 0.45, y / 0.45, salt + 9) * mid, m = value_noise(x / 3.5, y / 3.5, salt + 10);
      return {55.0f + 8 * n, 112.0f + 18 * n + 10 * m, 84.0f + 10 * n + 8 * m};
    }
  }
}

// Facade or tree wall colour at (s along the wall, h height).
cv::Vec3f wall_colour(const WallHit& w, double s, double h) {
  if (w.vegetation) {
    const float n = value_noise(s / 0.55, h / 0.55, w.facade), m = value_noise(s / 2.2, h / 2.2, w.facade + 1);
    return {38.0f + 14 * n, 98.0f + 30 * n + 14 * m, 52.0f + 16 * n + 8 * m};
  }
  static const float palette[][3] = {{170, 195, 215}, {160, 160, 160}, {75, 95, 150}, {212, 214, 216},
                                     {130, 198, 222}, {198, 182, 160}, {95, 115, 135}, {185, 205, 225}};
  const float* base = palette[w.facade % 8];
  const double shade = 0.78 + 0.22 * std::max(0.0, (w.normal_axis == 0 ? w.normal_sign * kSun[0] : w.normal_sign * kSun[1]) / 0.75);
  float n = 5.0f * value_noise(s / 1.3, h / 1.3, w.facade + 2);
  cv::Vec3f c(base[0] + n, base[1] + n, base[2] + n);
  const double spacing = 2.6 + 0.8 * unit(w.facade >> 7), floor_h = 3.0 + 0.4 * unit(w.facade >> 13);
  if (h > w.height - 0.45) {
    c *= 0.72f;  // cornice
  } else if (h < 3.3) {  // ground floor: shop windows and doors
    const double m = std::fmod(std::abs(s), spacing * 2);
    if (h > 0.5 && h < 2.7 && m > 0.5 && m < spacing * 2 - 0.5) {
      const float g = 45.0f + 20.0f * lattice_unit(int64_t(std::abs(s) / (spacing * 2)), 0, w.facade);
      c = cv::Vec3f(g + 12, g + 6, g);
    }
  } else {
    const double ms = std::fmod(std::abs(s), spacing), mh = std::fmod(h, floor_h);
    if (ms > 0.7 && ms < spacing - 0.7 && mh > 0.9 && mh < 2.3) {
      const float g = 50.0f + 45.0f * lattice_unit(int64_t(std::abs(s) / spacing), int64_t(h / floor_h), w.facade);
      c = cv::Vec3f(g + 18, g + 10, g);
      if (mh > 2.15 || ms < 0.8 || ms > spacing - 0.8) c = cv::Vec3f(200, 200, 200);  // frames
    }
  }
  return c * static_cast<float>(shade);
}

cv::Vec3f sky_colour(double azimuth, double elevation) {
  const float t = clamp01(static_cast<float>(elevation / 0.35));
  cv::Vec3f c = kHorizon * (1 - t) + kZenith * t;
  const float cloud = value_noise(azimuth * 9.0, elevation * 30.0, 77) + 0.5f * value_noise(azimuth * 23.0, elevation * 70.0, 78);
  const float a = clamp01((cloud - 0.15f) * 1.6f) * 0.8f;
  return c * (1 - a) + cv::Vec3f(238, 238, 240) * a;
}

inline float haze_amount(double depth) { return static_cast<float>(1.0 - std::exp(-depth / 420.0)); }
inline cv::Vec3f haze(const cv::Vec3f& c, float k) { return c * (1 - k) + kHorizon * k; }

// Clips a polygon (camera coordinates) to z >= kNearZ and projects it (shifted pixels).
bool project_polygon(const Camera& cam, const cv::Vec3d* in, int n, std::vector<cv::Point>& out,
                     std::vector<cv::Point2f>* exact = nullptr) {
  cv::Vec3d clipped[16];
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const cv::Vec3d& a = in[i];
    const cv::Vec3d& b = in[(i + 1) % n];
    const bool ia = a[2] >= kNearZ, ib = b[2] >= kNearZ;
    if (ia) clipped[m++] = a;
    if (ia != ib) {
      const double t = (kNearZ - a[2]) / (b[2] - a[2]);
      clipped[m++] = a + t * (b - a);
    }
  }
  out.clear();
  if (m < 3) return false;
  const double scale = 1 << kShift;
  for (int i = 0; i < m; ++i) {
    const double u = cam.cx + cam.f * clipped[i][0] / clipped[i][2];
    const double v = cam.cy + cam.f * clipped[i][1] / clipped[i][2];
    const double lim = 1e5;
    out.emplace_back(static_cast<int>(std::lround(std::clamp(u, -lim, lim) * scale)),
                     static_cast<int>(std::lround(std::clamp(v, -lim, lim) * scale)));
    if (exact) exact->emplace_back(static_cast<float>(std::clamp(u, -lim, lim)), static_cast<float>(std::clamp(v, -lim, lim)));
  }
  return true;
}

struct Quad {
  cv::Vec3d p[4];  // world: (u,v) = (0,0), (1,0), (1,1), (0,1)
  cv::Vec3d at(double u, double v) const { return p[0] + u * (p[1] - p[0]) + v * (p[3] - p[0]); }
};

}  // namespace

Camera Camera::at(const EgoState& ego) {
  Camera c;
  c.x = ego.x;
  c.y = ego.y;
  c.heading = ego.heading;
  return c;
}

cv::Vec3d Camera::to_camera(double wx, double wy, double wz) const {
  const double rx = wx - x, ry = wy - y;
  const double ch = std::cos(heading), sh = std::sin(heading);
  return {rx * sh - ry * ch, mount_height - wz, rx * ch + ry * sh};
}

namespace {

// One wall ray per image column: its direction on the ground and what it hits.
struct ColumnRays {
  std::vector<double> dxs, dys, wall_top, azimuth;  // [W]
  std::vector<float> wall_haze;                      // [W]
  std::vector<WallHit> walls;                        // [W]
};

ColumnRays cast_columns(const City& city, const Camera& cam) {
  const int W = cam.width;
  const double ch = std::cos(cam.heading), sh = std::sin(cam.heading);
  ColumnRays r{std::vector<double>(W), std::vector<double>(W), std::vector<double>(W, 1e9), std::vector<double>(W),
               std::vector<float>(W), std::vector<WallHit>(W)};
  for (int u = 0; u < W; ++u) {
    r.azimuth[u] = cam.heading - std::atan((u - cam.cx) / cam.f);
    const double k = (u - cam.cx) / cam.f;
    r.dxs[u] = ch + k * sh;  // forward + k * right; right = (sin h, -cos h)
    r.dys[u] = sh - k * ch;
    r.walls[u] = city.cast(cam.x, cam.y, r.dxs[u], r.dys[u], kFarWall);
    if (r.walls[u].hit) r.wall_top[u] = cam.cy - cam.f * (r.walls[u].height - cam.mount_height) / r.walls[u].t;
    r.wall_haze[u] = r.walls[u].hit ? haze_amount(r.walls[u].t) : 0.0f;
  }
  return r;
}

// The static scene: ground, wall or sky per pixel (colour [H, W] BGR, semantic, depth).
void draw_static_scene(const City& city, const Camera& cam, const ColumnRays& rays, Frame& fr) {
  const int W = cam.width, H = cam.height;
  const uint64_t salt = city.seed() * 31 + 5;
  const float inf = std::numeric_limits<float>::infinity();
  for (int v = 0; v < H; ++v) {
    auto* col = fr.colour.ptr<cv::Vec3b>(v);
    auto* sem = fr.semantic.ptr<uint8_t>(v);
    auto* dep = fr.depth.ptr<float>(v);
    const double below = v - cam.cy;
    const double zg = below > 0.5 ? cam.f * cam.mount_height / below : -1;
    const double elevation = std::atan2(-below, cam.f);
    const double fp = zg > 0 ? zg / cam.f * std::sqrt(1 + zg * zg / (cam.mount_height * cam.mount_height)) * 0.5 : 0;
    const float ground_haze = zg > 0 ? haze_amount(zg) : 0.0f;
    for (int u = 0; u < W; ++u) {
      const WallHit& w = rays.walls[u];
      cv::Vec3f c;
      if (zg > 0 && (!w.hit || zg < w.t)) {
        const double gx = cam.x + zg * rays.dxs[u], gy = cam.y + zg * rays.dys[u];
        const GroundInfo g = city.ground(gx, gy, std::min(fp, 2.0));
        c = haze(ground_colour(g, gx, gy, fp, salt), ground_haze);
        sem[u] = g.semantic;
        dep[u] = static_cast<float>(zg);
      } else if (w.hit && v >= rays.wall_top[u]) {
        const double h = cam.mount_height - below * w.t / cam.f;
        c = haze(wall_colour(w, w.s, h), rays.wall_haze[u]);
        sem[u] = w.vegetation ? 8 : 2;
        dep[u] = static_cast<float>(w.t);
      } else {
        c = sky_colour(rays.azimuth[u], elevation);
        sem[u] = 10;
        dep[u] = inf;
      }
      col[u] = cv::Vec3b(to_u8(c[0]), to_u8(c[1]), to_u8(c[2]));
    }
  }
}

// The agents that may be in view, far to near (painter's order); fills fr.agent_poses.
std::vector<int> agents_in_view(const Camera& cam, const std::vector<Agent>& agents, Frame& fr) {
  std::vector<int> order;
  std::vector<double> zc(agents.size());
  fr.agent_poses.resize(agents.size());
  for (size_t i = 0; i < agents.size(); ++i) {
    const Agent& a = agents[i];
    fr.agent_poses[i] = {a.x, a.y, a.heading, 0};
    const cv::Vec3d c = cam.to_camera(a.x, a.y, 0);
    zc[i] = c[2];
    const double reach = 0.5 * a.length + 1.0;
    if (c[2] < -reach || c[2] > 230) continue;
    if (c[2] > reach && std::abs(c[0]) - reach > c[2] * (cam.cx + 40) / cam.f) continue;  // outside the view
    order.push_back(static_cast<int>(i));
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) { return zc[a] > zc[b]; });
  return order;
}

// Soft contact shadows under the agents, darkening road, sidewalk and terrain only.
void draw_shadows(const Camera& cam, const std::vector<Agent>& agents, const std::vector<int>& order, Frame& fr) {
  const int W = cam.width, H = cam.height;
  cv::Mat shadow = cv::Mat::zeros(H, W, CV_8UC1);
  std::vector<cv::Point> poly;
  for (int i : order) {
    const Agent& a = agents[i];
    const double c = std::cos(a.heading), s = std::sin(a.heading);
    const double hx = 0.5 * a.length + 0.25, hy = 0.5 * a.width + 0.25;
    cv::Vec3d q[4];
    const double corners[4][2] = {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}};
    for (int k = 0; k < 4; ++k)
      q[k] = cam.to_camera(a.x + corners[k][0] * c - corners[k][1] * s, a.y + corners[k][0] * s + corners[k][1] * c, 0.01);
    if (project_polygon(cam, q, 4, poly)) cv::fillConvexPoly(shadow, poly, cv::Scalar(150), cv::LINE_AA, kShift);
  }
  for (int v = 0; v < H; ++v) {
    const uint8_t* sh_row = shadow.ptr<uint8_t>(v);
    auto* col = fr.colour.ptr<cv::Vec3b>(v);
    const uint8_t* sem = fr.semantic.ptr<uint8_t>(v);
    for (int u = 0; u < W; ++u)
      if (sh_row[u] && (sem[u] == 0 || sem[u] == 1 || sem[u] == 9)) {
        const int k = 256 - sh_row[u];
        col[u] = cv::Vec3b((col[u][0] * k) >> 8, (col[u][1] * k) >> 8, (col[u][2] * k) >> 8);
      }
  }
}

// Windows, windscreen and lights painted on face f (0 front, 1 back, 2 left, 3 right) of a part.
template <class Decal>
void draw_decals(const Part& p, int f, double light, Decal&& decal) {
  const cv::Scalar glass(78 * light, 64 * light, 52 * light);
  if (p.decal == 1) decal(0.07, 0.93, 0.1, 0.9, glass);
  if (p.decal == 3 && f == 0) decal(0.07, 0.93, 0.55, 0.9, glass);
  if (p.decal == 3 && (f == 2 || f == 3)) decal(f == 2 ? 0.78 : 0.04, f == 2 ? 0.96 : 0.22, 0.55, 0.88, glass);
  if ((p.decal == 2 || p.decal == 3) && f == 1) {
    const double v0 = p.decal == 2 ? 0.45 : 0.1, v1 = p.decal == 2 ? 0.75 : 0.22;
    decal(0.04, 0.2, v0, v1, cv::Scalar(35, 35, 185));
    decal(0.8, 0.96, v0, v1, cv::Scalar(35, 35, 185));
  }
  if ((p.decal == 2 || p.decal == 3) && f == 0) {
    const double v0 = p.decal == 2 ? 0.5 : 0.12, v1 = p.decal == 2 ? 0.75 : 0.25;
    decal(0.04, 0.2, v0, v1, cv::Scalar(205, 228, 238));
    decal(0.8, 0.96, v0, v1, cv::Scalar(205, 228, 238));
  }
}

// Agent i as flat-shaded boxes of parts, far to near: colour, semantic, ids (and faces).
// Updates min_z[i] (nearest camera z of its corners) and hull[i] (its projected corners).
void draw_agent(const Camera& cam, const Agent& a, int i, bool with_faces, Frame& fr, double& min_z,
                std::vector<cv::Point2f>& hull) {
  const double c = std::cos(a.heading), s = std::sin(a.heading);
  const uint16_t id = static_cast<uint16_t>(i + 1);
  const cv::Vec3d cam_pos(cam.x, cam.y, cam.mount_height);
  std::vector<cv::Point> poly;
  auto world = [&](double lx, double ly, double lz) {
    return cv::Vec3d(a.x + lx * c - ly * s, a.y + lx * s + ly * c, lz);
  };
  // parts far to near
  std::vector<std::pair<double, const Part*>> parts;
  for (const Part& p : a.parts) {
    const cv::Vec3d mid = world(0.5 * (p.x0 + p.x1), 0.5 * (p.y0 + p.y1), 0.5 * (p.z0 + p.z1));
    parts.push_back({cv::norm(mid - cam_pos), &p});
  }
  std::sort(parts.begin(), parts.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  for (const auto& [dist, part] : parts) {
    const Part& p = *part;
    const double X[2] = {p.x0, p.x1}, Y[2] = {p.y0, p.y1}, Z[2] = {p.z0, p.z1};
    for (int xi = 0; xi < 2; ++xi)
      for (int yi = 0; yi < 2; ++yi)
        for (int zi = 0; zi < 2; ++zi) {
          const cv::Vec3d w = world(X[xi], Y[yi], Z[zi]);
          min_z = std::min(min_z, std::max(kNearZ, cam.to_camera(w[0], w[1], w[2])[2]));
        }
    // faces: front, back, left, right, top; (u, v) = (along, up) or (x, y) on top
    const double L[5][4][3] = {
        {{p.x1, p.y0, p.z0}, {p.x1, p.y1, p.z0}, {p.x1, p.y1, p.z1}, {p.x1, p.y0, p.z1}},
        {{p.x0, p.y1, p.z0}, {p.x0, p.y0, p.z0}, {p.x0, p.y0, p.z1}, {p.x0, p.y1, p.z1}},
        {{p.x0, p.y1, p.z0}, {p.x1, p.y1, p.z0}, {p.x1, p.y1, p.z1}, {p.x0, p.y1, p.z1}},
        {{p.x1, p.y0, p.z0}, {p.x0, p.y0, p.z0}, {p.x0, p.y0, p.z1}, {p.x1, p.y0, p.z1}},
        {{p.x0, p.y0, p.z1}, {p.x1, p.y0, p.z1}, {p.x1, p.y1, p.z1}, {p.x0, p.y1, p.z1}}};
    const cv::Vec3d normals[5] = {{c, s, 0}, {-c, -s, 0}, {-s, c, 0}, {s, -c, 0}, {0, 0, 1}};
    for (int f = 0; f < 5; ++f) {
      Quad quad;
      for (int k = 0; k < 4; ++k) quad.p[k] = world(L[f][k][0], L[f][k][1], L[f][k][2]);
      const cv::Vec3d centre = 0.25 * (quad.p[0] + quad.p[1] + quad.p[2] + quad.p[3]);
      if (normals[f].dot(cam_pos - centre) <= 0) continue;
      cv::Vec3d camq[4];
      for (int k = 0; k < 4; ++k) camq[k] = cam.to_camera(quad.p[k][0], quad.p[k][1], quad.p[k][2]);
      if (!project_polygon(cam, camq, 4, poly, &hull)) continue;
      const double light = f == 4 ? 1.0 : 0.62 + 0.38 * std::max(0.0, normals[f].dot(kSun)) / 0.8;
      const double top_gain = f == 4 ? 1.05 : 1.0;
      cv::Scalar colour(p.bgr[0] * light * top_gain, p.bgr[1] * light * top_gain, p.bgr[2] * light * top_gain);
      cv::fillConvexPoly(fr.colour, poly, colour, cv::LINE_AA, kShift);
      cv::fillConvexPoly(fr.semantic, poly, cv::Scalar(p.semantic), cv::LINE_8, kShift);
      cv::fillConvexPoly(fr.ids, poly, cv::Scalar(id), cv::LINE_8, kShift);
      if (with_faces) {
        fr.drawn_faces.push_back({i, normals[f], normals[f].dot(quad.p[0])});
        cv::fillConvexPoly(fr.faces, poly, cv::Scalar(double(fr.drawn_faces.size())), cv::LINE_8, kShift);
      }
      if (f == 4) continue;
      draw_decals(p, f, light, [&](double u0, double u1, double v0, double v1, cv::Scalar col) {
        cv::Vec3d d[4] = {quad.at(u0, v0), quad.at(u1, v0), quad.at(u1, v1), quad.at(u0, v1)};
        for (auto& e : d) e = cam.to_camera(e[0], e[1], e[2]);
        if (project_polygon(cam, d, 4, poly)) cv::fillConvexPoly(fr.colour, poly, col, cv::LINE_AA, kShift);
      });
    }
  }
}

// Occlusion by walls (a car behind a building corner: the static pixels come back), and each
// agent's visible extent and pixel count.
std::vector<DrawnObject> occlude_and_measure(const Camera& cam, const ColumnRays& rays, const std::vector<double>& min_z,
                                             const cv::Mat& static_colour, const cv::Mat& static_semantic,
                                             bool with_faces, Frame& fr) {
  const int W = cam.width, H = cam.height;
  std::vector<DrawnObject> drawn(min_z.size());
  for (size_t i = 0; i < drawn.size(); ++i) {
    drawn[i].agent = static_cast<int>(i);
    drawn[i].x1 = W;
    drawn[i].y1 = H;
    drawn[i].x2 = drawn[i].y2 = -1;
  }
  for (int v = 0; v < H; ++v) {
    uint16_t* idr = fr.ids.ptr<uint16_t>(v);
    for (int u = 0; u < W; ++u) {
      if (!idr[u]) continue;
      const int i = idr[u] - 1;
      if (rays.walls[u].hit && v >= rays.wall_top[u] && rays.walls[u].t < min_z[i]) {
        fr.colour.at<cv::Vec3b>(v, u) = static_colour.at<cv::Vec3b>(v, u);
        fr.semantic.at<uint8_t>(v, u) = static_semantic.at<uint8_t>(v, u);
        idr[u] = 0;
        if (with_faces) fr.faces.at<int32_t>(v, u) = 0;
        continue;
      }
      DrawnObject& d = drawn[i];
      ++d.visible_px;
      d.x1 = std::min(d.x1, u);
      d.x2 = std::max(d.x2, u + 1);
      d.y1 = std::min(d.y1, v);
      d.y2 = std::max(d.y2, v + 1);
    }
  }
  return drawn;
}

}  // namespace

Frame render_frame(const City& city, const Camera& cam, const std::vector<Agent>& agents, bool with_faces) {
  const int W = cam.width, H = cam.height;
  Frame fr;
  fr.camera = cam;
  fr.colour.create(H, W, CV_8UC3);     // [H, W] BGR
  fr.semantic.create(H, W, CV_8UC1);   // [H, W] train ids
  fr.ids = cv::Mat::zeros(H, W, CV_16UC1);
  fr.depth.create(H, W, CV_32FC1);
  if (with_faces) fr.faces = cv::Mat::zeros(H, W, CV_32SC1);

  const ColumnRays rays = cast_columns(city, cam);
  draw_static_scene(city, cam, rays, fr);
  const std::vector<int> order = agents_in_view(cam, agents, fr);
  draw_shadows(cam, agents, order, fr);
  const cv::Mat static_colour = fr.colour.clone(), static_semantic = fr.semantic.clone();
  std::vector<double> min_z(agents.size(), 1e9);
  std::vector<std::vector<cv::Point2f>> hull_points(agents.size());
  for (int i : order) draw_agent(cam, agents[i], i, with_faces, fr, min_z[i], hull_points[i]);
  std::vector<DrawnObject> drawn =
      occlude_and_measure(cam, rays, min_z, static_colour, static_semantic, with_faces, fr);

  // Each visible agent's full projected area within the image (for the occlusion fraction).
  const std::vector<cv::Point2f> image_rect = {{0, 0}, {float(W), 0}, {float(W), float(H)}, {0, float(H)}};
  for (auto& d : drawn) {
    if (d.visible_px == 0) continue;
    std::vector<cv::Point2f> hull, inter;
    cv::convexHull(hull_points[d.agent], hull);
    if (hull.size() >= 3 && cv::intersectConvexConvex(hull, image_rect, inter) > 0)
      d.full_area = cv::contourArea(inter);
    d.full_area = std::max(d.full_area, double(d.visible_px));
    fr.objects.push_back(d);
  }
  return fr;
}

cv::Mat true_flow(const Frame& prev, const Camera& next, const std::vector<const Pose*>& next_poses) {
  const Camera& cam = prev.camera;
  const int W = cam.width, H = cam.height;
  cv::Mat flow(H, W, CV_32FC2);
  const double ch = std::cos(cam.heading), sh = std::sin(cam.heading);
  const cv::Vec3d cam_pos(cam.x, cam.y, cam.mount_height);
  for (int v = 0; v < H; ++v) {
    const float* dep = prev.depth.ptr<float>(v);
    const int32_t* fc = prev.faces.empty() ? nullptr : prev.faces.ptr<int32_t>(v);
    auto* out = flow.ptr<cv::Vec2f>(v);
    for (int u = 0; u < W; ++u) {
      // ray of the pixel, parametrised by camera depth
      const double k = (u - cam.cx) / cam.f, kv = (v - cam.cy) / cam.f;
      const cv::Vec3d ray(ch + k * sh, sh - k * ch, -kv);
      cv::Vec3d point;
      bool at_infinity = false;
      const int face = fc ? fc[u] : 0;
      if (face > 0) {
        const DrawnFace& df = prev.drawn_faces[face - 1];
        const double denom = df.normal.dot(ray);
        const double z = std::abs(denom) > 1e-9 ? (df.offset - df.normal.dot(cam_pos)) / denom : 1e3;
        point = cam_pos + std::max(z, kNearZ) * ray;
        const Pose& p0 = prev.agent_poses[df.agent];
        const Pose* p1 = df.agent < int(next_poses.size()) ? next_poses[df.agent] : nullptr;
        if (p1) {  // move with the object: into its frame at t-1, out of it at t
          const double rx = point[0] - p0.x, ry = point[1] - p0.y;
          const double c0 = std::cos(p0.heading), s0 = std::sin(p0.heading);
          const double lx = rx * c0 + ry * s0, ly = -rx * s0 + ry * c0;
          const double c1 = std::cos(p1->heading), s1 = std::sin(p1->heading);
          point[0] = p1->x + lx * c1 - ly * s1;
          point[1] = p1->y + lx * s1 + ly * c1;
        }
      } else if (std::isinf(dep[u])) {
        at_infinity = true;
      } else {
        point = cam_pos + static_cast<double>(dep[u]) * ray;
      }
      double u1, v1;
      if (at_infinity) {
        const double c1 = std::cos(next.heading), s1 = std::sin(next.heading);
        const double fwd = ray[0] * c1 + ray[1] * s1, right = ray[0] * s1 - ray[1] * c1;
        u1 = next.cx + next.f * right / fwd;
        v1 = next.cy + next.f * (-ray[2]) / fwd;
      } else {
        const cv::Vec3d q = next.to_camera(point[0], point[1], point[2]);
        const double z = std::max(q[2], 0.05);
        u1 = next.cx + next.f * q[0] / z;
        v1 = next.cy + next.f * q[1] / z;
      }
      out[u] = cv::Vec2f(static_cast<float>(u1 - u), static_cast<float>(v1 - v));
    }
  }
  return flow;
}

std::string encode_flo(const cv::Mat& flow) {
  const int32_t w = flow.cols, h = flow.rows;
  std::string bytes(12 + size_t(w) * h * 8, '\0');
  const float magic = 202021.25f;
  std::memcpy(&bytes[0], &magic, 4);
  std::memcpy(&bytes[4], &w, 4);
  std::memcpy(&bytes[8], &h, 4);
  for (int v = 0; v < h; ++v) std::memcpy(&bytes[12 + size_t(v) * w * 8], flow.ptr<float>(v), size_t(w) * 8);
  return bytes;
}

std::vector<std::vector<std::pair<float, float>>> project_lanes(const City& city, const Camera& cam, const RoadRef& road) {
  std::vector<std::vector<std::pair<float, float>>> lanes;
  if (road.index < 0) return lanes;
  const RoadSpec& spec = city.spec(road.axis, road.index);
  const double line = city.lines(road.axis)[road.index];
  const bool ew = road.axis == Axis::kEastWest;
  const Axis other = ew ? Axis::kNorthSouth : Axis::kEastWest;
  const double cam_along = ew ? cam.x : cam.y, cam_cross = ew ? cam.y : cam.x;
  const int left = -City::right_sign(road.axis, road.dir);  // cross-coordinate sign of "left"
  struct Line {
    double offset;  // cross offset from the road centre
    bool centre;
    double lateral;  // + left of the ego
  };
  std::vector<Line> lines;
  lines.push_back({0.0, true, 0});
  for (int k = 1; k <= spec.lanes; ++k) {
    lines.push_back({k * spec.lane_width, false, 0});
    lines.push_back({-k * spec.lane_width, false, 0});
  }
  for (auto& l : lines) l.lateral = (line + l.offset - cam_cross) * left;
  std::vector<const Line*> lefts, rights;
  for (const auto& l : lines) (l.lateral > 0 ? lefts : rights).push_back(&l);
  std::sort(lefts.begin(), lefts.end(), [](auto a, auto b) { return a->lateral < b->lateral; });
  std::sort(rights.begin(), rights.end(), [](auto a, auto b) { return a->lateral > b->lateral; });
  std::vector<const Line*> chosen;
  for (size_t i = 0; i < lefts.size() && i < 2; ++i) chosen.push_back(lefts[i]);
  for (size_t i = 0; i < rights.size() && i < 2; ++i) chosen.push_back(rights[i]);
  for (const Line* l : chosen) {
    // the first painted run ahead of the camera, sampled every metre
    std::vector<cv::Point2d> pts;
    bool started = false;
    for (int m = 0; m <= 140; ++m) {
      const double a = cam_along + road.dir * (m - 2.0);
      const int jn = city.nearest_road(other, a);
      const bool clear = std::abs(a - city.lines(other)[jn]) > city.spec(other, jn).carriageway_half() + 5.2;
      const bool painted = clear && (!l->centre || city.centre_marking(road.axis, road.index, a) != Marking::kNone);
      if (!painted) {
        if (started) break;
        if (m > 40) break;
        continue;
      }
      const double c = line + l->offset;
      const cv::Vec3d q = cam.to_camera(ew ? a : c, ew ? c : a, 0);
      if (q[2] < 1.0) continue;
      started = true;
      pts.emplace_back(cam.cx + cam.f * q[0] / q[2], cam.cy + cam.f * q[1] / q[2]);
    }
    if (pts.size() < 2) continue;
    std::vector<std::pair<float, float>> lane;
    const int bottom = cam.height - 5;
    for (int y = bottom; y > cam.cy + 3; y -= 10) {
      for (size_t i = 0; i + 1 < pts.size(); ++i) {
        const double y0 = pts[i].y, y1 = pts[i + 1].y;
        if ((y0 - y) * (y1 - y) > 0 || y0 == y1) continue;
        const double t = (y - y0) / (y1 - y0);
        const double x = pts[i].x + t * (pts[i + 1].x - pts[i].x);
        if (x >= 0 && x < cam.width) lane.emplace_back(static_cast<float>(x), static_cast<float>(y));
        break;
      }
    }
    if (lane.size() >= 2) lanes.push_back(std::move(lane));
  }
  std::sort(lanes.begin(), lanes.end(), [](const auto& a, const auto& b) { return a.front().first < b.front().first; });
  return lanes;
}

}  // namespace toi::synth
