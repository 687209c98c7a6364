#include "data/types.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace toi::data {

double OxtsRecord::yaw_rate_deg_s() const { return yaw_rate_rad_s() * 180.0 / M_PI; }

std::string Drive::image_path(int frame) const {
  char name[32];
  std::snprintf(name, sizeof name, "%010d.png", frame);
  return raw_dir + "/image_02/data/" + name;
}

std::vector<int> Drive::annotated_frames() const {
  std::vector<int> frames;
  for (const auto& r : rows) frames.push_back(r.frame);
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  return frames;
}

}  // namespace toi::data
