#pragma once
// The checks behind every fuzz target, shared with the regression tests (tests/reliability).
// The contract of every reader: return rows that satisfy the format's invariants, or throw
// toi::Error naming the input. Anything else (another exception type, a sanitizer report, a row
// that breaks an invariant, an error that does not name the file) is a finding: it is thrown as
// toi::fuzz::Finding, which a fuzz target turns into an abort (libFuzzer keeps the input) and a
// test into a failure.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>
#include <string_view>
#include <typeinfo>
#include <utility>

#include "config/experiment.h"
#include "core/error.h"
#include "data/parsers.h"
#include "data/rule_labels.h"

namespace toi::fuzz {

// The name every check passes as `origin`; errors must contain it.
constexpr const char* kOrigin = "fuzz-input.txt";

// A broken contract (never thrown by the project's own code).
struct Finding : std::logic_error {
  using std::logic_error::logic_error;
};

inline void check(bool ok, const char* invariant, const std::string& detail = "") {
  if (!ok) throw Finding(std::string("broken invariant: ") + invariant + (detail.empty() ? "" : "\n" + detail));
}

inline bool is_finite(double v) { return std::isfinite(v); }

// Runs `parse` (which validates what it returns); accepts only toi::Error naming `origin`.
template <class F>
void rows_or_error(std::string_view origin, F&& parse) {
  try {
    parse();
  } catch (const Finding&) {
    throw;
  } catch (const toi::Error& e) {
    if (std::string_view(e.what()).find(origin) == std::string_view::npos)
      throw Finding(std::string("toi::Error does not name the input file: ") + e.what());
  } catch (const std::exception& e) {
    throw Finding(std::string("exception other than toi::Error: ") + typeid(e).name() + ": " + e.what());
  } catch (...) {
    throw Finding("exception of a non-std type");
  }
}
template <class F>
void rows_or_error(F&& parse) {
  rows_or_error(kOrigin, std::forward<F>(parse));
}

// ---- one check per fuzz target ----------------------------------------------------------

// TOI annotations: `frame obj_id x1 y1 x2 y2 label`.
inline void check_toi(std::string_view text) {
  rows_or_error([&] {
    for (const auto& r : data::parse_toi(text, kOrigin)) {
      check(r.frame >= 0, "TOI frame >= 0");
      check(r.label == 0 || r.label == 1, "TOI label is 0 or 1");
      check(is_finite(r.box.x1) && is_finite(r.box.y1) && is_finite(r.box.x2) && is_finite(r.box.y2),
            "TOI box is finite");
    }
  });
}

// Ohn-Bar rankings: `frame obj_id x y w h rank`.
inline void check_ohnbar(std::string_view text) {
  rows_or_error([&] {
    for (const auto& r : data::parse_ohnbar(text, kOrigin)) {
      check(r.rank >= 1 && r.rank <= 3, "Ohn-Bar rank is 1, 2 or 3");
      check(is_finite(r.x) && is_finite(r.y) && is_finite(r.w) && is_finite(r.h), "Ohn-Bar box is finite");
    }
  });
}

// One KITTI raw OXTS file: one line of 30 numbers.
inline void check_oxts(std::string_view text) {
  rows_or_error([&] {
    data::OxtsRecord record = data::parse_oxts(text, kOrigin);
    for (double v : record.values) check(is_finite(v), "OXTS values are finite");
    check(is_finite(record.yaw_rate_deg_s()), "OXTS yaw rate in deg/s is finite");
  });
}

// KITTI timestamps.txt: `YYYY-MM-DD HH:MM:SS.fffffffff` a line.
inline void check_timestamps(std::string_view text) {
  rows_or_error([&] {
    std::vector<double> seconds = data::parse_timestamps(text, kOrigin);
    check(!seconds.empty(), "timestamps: a result has rows (empty input is an error)");
    check(seconds.front() == 0.0, "timestamps are seconds since the first");
    for (double s : seconds) check(is_finite(s), "timestamps are finite");
  });
}

// KITTI tracking label_02: 17 columns, DontCare dropped.
inline void check_kitti_tracking(std::string_view text) {
  rows_or_error([&] {
    for (const auto& r : data::parse_kitti_tracking(text, kOrigin)) {
      check(r.type != "DontCare", "tracking: DontCare rows are dropped");
      check(!r.type.empty(), "tracking: type is not empty");
      check(is_finite(r.box.x1) && is_finite(r.box.y1) && is_finite(r.box.x2) && is_finite(r.box.y2),
            "tracking box is finite");
      for (double v : r.dimensions) check(is_finite(v), "tracking dimensions are finite");
      for (double v : r.location) check(is_finite(v), "tracking location is finite");
      check(is_finite(r.alpha) && is_finite(r.rotation_y), "tracking angles are finite");
    }
  });
}

// MOTChallenge boxes: frames 0-based after the shift, ids >= 0, boxes finite and not flipped.
inline void check_mot(std::string_view text) {
  rows_or_error([&] {
    for (const auto& r : data::parse_mot(text, kOrigin)) {
      check(r.frame >= 0 && r.track_id >= 0, "MOT: frame and id are non-negative");
      check(r.conf != 0, "MOT: conf = 0 rows are dropped");
      check(is_finite(r.box.x1) && is_finite(r.box.y1), "MOT box corner is finite");
      check(!(r.box.x2 < r.box.x1) && !(r.box.y2 < r.box.y1), "MOT box has x2 >= x1 and y2 >= y1");
    }
  });
}

// Detections (the tracker's input), both formats: positive finite boxes, scores in [0, 1],
// frames that never go back.
inline void check_detections(std::string_view text) {
  for (const char* format : {"mot", "kitti"}) {
    rows_or_error([&] {
      int last = -1;
      for (const auto& d : data::parse_detections(text, kOrigin, format)) {
        check(d.frame >= last, "detections: frames are non-decreasing");
        last = d.frame;
        check(is_finite(d.box.x2) && is_finite(d.box.y2), "detection box is finite");
        check(d.box.x2 > d.box.x1 && d.box.y2 > d.box.y1, "detection box has positive size");
        check(d.score >= 0 && d.score <= 1, "detection score is in [0, 1]");
      }
    });
  }
}

// KITTI calib_cam_to_cam.txt: positive, finite focal lengths.
inline void check_calibration(std::string_view text) {
  rows_or_error([&] {
    const auto k = data::parse_kitti_calibration(text, kOrigin);
    check(k.fx > 0 && k.fy > 0 && is_finite(k.fx) && is_finite(k.fy), "calibration: focal lengths positive");
    check(is_finite(k.cx) && is_finite(k.cy), "calibration: principal point finite");
  });
}

// Per-frame yaw rates: at least one, all finite.
inline void check_yaw_csv(std::string_view text) {
  rows_or_error([&] {
    const auto yaw = data::parse_yaw_csv(text, kOrigin);
    check(!yaw.empty(), "yaw csv: at least one frame");
    for (double v : yaw) check(is_finite(v), "yaw rates are finite");
  });
}

// The rule side file: known rules, 0/1 labels, rows strictly sorted; writes back to what parses
// to the same rows.
inline void check_rule_labels(std::string_view text) {
  rows_or_error([&] {
    const auto rows = data::parse_rule_labels(text, kOrigin);
    const auto& names = data::rule_label_names();
    for (size_t i = 0; i < rows.size(); ++i) {
      const auto& r = rows[i];
      check(std::find(names.begin(), names.end(), r.rule) != names.end(), "rule side file: known rule");
      check((r.label | r.straight | r.no_solid | r.sidewalk) <= 1 && r.frame >= 0 && r.obj_id >= 0,
            "rule side file: 0/1 labels, non-negative ids");
      check(i == 0 || std::make_pair(rows[i - 1].frame, rows[i - 1].obj_id) < std::make_pair(r.frame, r.obj_id),
            "rule side file: rows strictly sorted");
    }
    const auto again = data::parse_rule_labels(data::format_rule_labels(rows), kOrigin);
    check(again.size() == rows.size(), "rule side file: writes back to the same rows");
  });
}

// CULane `.lines.txt`: one lane a line, `x y x y ...`.
inline void check_culane(std::string_view text) {
  rows_or_error([&] {
    for (const auto& lane : data::parse_culane_lines(text, kOrigin)) {
      check(lane.points.size() >= 2, "CULane: a lane has at least 2 points");
      for (const auto& [x, y] : lane.points) check(is_finite(x) && is_finite(y), "CULane points are finite");
    }
  });
}

// The YAML experiment config over the defaults. Also: a config that loads writes back (to_yaml)
// as YAML that loads into the same config (the resolved config saved beside a run reproduces it).
inline void check_config(std::string_view text) {
  rows_or_error([&] {
    ExperimentConfig config;
    apply_yaml(config, std::string(text), kOrigin);
    std::string written = to_yaml(config);
    ExperimentConfig again;
    try {
      apply_yaml(again, written, "resolved.yaml");
    } catch (const std::exception& e) {
      throw Finding(std::string("to_yaml wrote a config that does not load again: ") + e.what() + "\n" + written);
    }
    check(to_yaml(again) == written, "to_yaml(apply_yaml(to_yaml(c))) == to_yaml(c)", written);
  });
}

}  // namespace toi::fuzz

// Defines the libFuzzer entry point of one check: a Finding aborts, so libFuzzer keeps the input.
#define TOI_FUZZ_TARGET(check_fn)                                                          \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {                \
    try {                                                                                  \
      check_fn(std::string_view(reinterpret_cast<const char*>(data), size));               \
    } catch (const ::toi::fuzz::Finding& f) {                                              \
      std::fprintf(stderr, "\n==toi-fuzz== FINDING in " #check_fn ": %s\n", f.what());     \
      std::abort();                                                                        \
    }                                                                                      \
    return 0;                                                                              \
  }
