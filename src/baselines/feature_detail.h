#pragma once
// Internal to src/baselines: the pieces the two feature sets share (features.h documents them).
#include <string>
#include <vector>

#include "baselines/config.h"
#include "baselines/features.h"
#include "data/types.h"

namespace toi::baselines::detail {

// Frame-relative y of the horizon (the Ohn-Bar features' angle and the corridor heuristic).
inline constexpr double kHorizon = 0.45;

// A box in frame-relative units (x / width, y / height).
struct RelBox {
  double x1 = 0, y1 = 0, x2 = 0, y2 = 0;
  double cx() const { return 0.5 * (x1 + x2); }
  double cy() const { return 0.5 * (y1 + y2); }
  double w() const { return x2 - x1; }
  double h() const { return y2 - y1; }
  double bottom() const { return y2; }
};
RelBox relative(const data::Box& box, FrameSize size);

// clip.yaw_rate_deg_s / 2.2 clipped to [-5, 5].
double ego_yaw_feature(const data::Clip& clip);

// Throws toi::Error unless the object has T >= 1 boxes and as many observed flags.
void check_object(const data::Clip& clip, const data::ClipObject& object);

std::vector<std::string> box_feature_names(const BaselineConfig& config);
std::vector<std::string> ohnbar_feature_names(int window);

// One row per object of the clip, pushed onto `out` ([objects * cols] floats).
void append_box_rows(const data::Clip& clip, FrameSize size, const BaselineConfig& config,
                     std::vector<float>& out);
void append_ohnbar_rows(const data::Clip& clip, FrameSize size, const BaselineConfig& config,
                        std::vector<float>& out);

}  // namespace toi::baselines::detail
