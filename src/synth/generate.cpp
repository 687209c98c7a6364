#include "synth/generate.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <tuple>

#include "core/error.h"
#include "core/fs.h"
#include "core/progress.h"
#include "data/parsers.h"
#include "data/rule_labels.h"
#include "synth/detections.h"
#include "synth/oxts.h"
#include "synth/render.h"
#include "synth/sim.h"

namespace toi::synth {
namespace {

constexpr int kPreviewTiles = 16;
constexpr double kDriveStartHour = 13.0;

// The side file's rows of a drive's labels, sorted by (frame, obj_id) as the TOI file.
std::vector<data::RuleLabel> rule_labels(std::vector<LabelRecord> labels) {
  std::sort(labels.begin(), labels.end(),
            [](const LabelRecord& a, const LabelRecord& b) { return std::tie(a.frame, a.obj_id) < std::tie(b.frame, b.obj_id); });
  std::vector<data::RuleLabel> rows;
  for (const auto& l : labels) {
    const auto& c = l.counterfactual;
    rows.push_back({l.frame, l.obj_id, l.label, l.matched ? rule_name(l.rule) : "none", l.flipped, c.straight,
                    c.no_solid, c.sidewalk});
  }
  return rows;
}

std::string frame_name(int frame, const char* ext) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%010d%s", frame, ext);
  return buf;
}

std::string drive_id(int index) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%04d", index + 1);
  return buf;
}

std::string encode_png(const cv::Mat& image, int level, const std::string& path) {
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, level}))
    throw Error(path, 0, "cannot encode PNG");
  return std::string(bytes.begin(), bytes.end());
}

std::string lanes_text(const std::vector<std::vector<std::pair<float, float>>>& lanes) {
  std::string out;
  char buf[48];
  for (const auto& lane : lanes) {
    for (size_t i = 0; i < lane.size(); ++i) {
      std::snprintf(buf, sizeof buf, i ? " %.3f %.0f" : "%.3f %.0f", lane[i].first, lane[i].second);
      out += buf;
    }
    out += "\n";
  }
  return out;
}

// Per-frame files: written to a temporary beside the target and renamed into place, so a killed
// run never leaves a half-written frame that looks whole. Not fsynced (unlike atomic_write):
// an fsync per frame file costs about 70 ms on this machine, 4 files a frame.
void write_frame_file(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw Error(path, 0, "cannot write (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw Error(path, 0, "cannot rename temporary into place");
}

struct PreviewTile {
  int drive = 0, frame = 0;
  cv::Mat image;  // half size, boxes drawn
};

struct DriveOutput {
  DriveSummary summary;
  std::vector<PreviewTile> tiles;
};

DriveOutput run_drive(const SynthConfig& config, const std::string& out, int index, const std::vector<int>& preview_frames,
                      const std::function<void()>& on_frame) {
  DriveOutput result;
  DriveSummary& sum = result.summary;
  sum.id = drive_id(index);
  sum.frames = config.frames;
  const uint64_t base = hash3(static_cast<uint64_t>(config.seed), static_cast<uint64_t>(index), 0x5eed);
  const double extent = 400.0 + config.frames * DriveSim::kFrameDt * 16.0;
  const City city(hash3(base, 1), extent);
  DriveSim sim(city, config, hash3(base, 2), config.frames);
  Rng oxts_noise(hash3(base, 3));
  std::optional<DetectorSim> detector;
  if (config.detections.enabled)
    detector.emplace(config.detections, Camera{},  // every frame's camera has these intrinsics
                     hash3(base, 7, static_cast<uint64_t>(config.detections.seed_offset)));

  const std::string raw = out + "/raw/2011_09_26/2011_09_26_drive_" + sum.id + "_sync";
  const std::string image_dir = raw + "/image_02/data", oxts_dir = raw + "/oxts/data";
  const std::string lanes_dir = out + "/lanes/" + sum.id, semantic_dir = out + "/semantic/" + sum.id,
                    flow_dir = out + "/flow/" + sum.id;
  make_dirs(image_dir);
  make_dirs(oxts_dir);
  if (config.lanes) make_dirs(lanes_dir);
  if (config.semantic) make_dirs(semantic_dir);
  if (config.flow) make_dirs(flow_dir);

  std::string annotations, image_times, oxts_times;
  std::vector<data::Detection> detections;
  const double start = kDriveStartHour * 3600 + index * 53.0 + 0.3 * unit(hash3(base, 4));
  Frame prev;
  std::vector<int> prev_ids;  // agent ids of prev's agent indices
  int run_left = 0, run_right = 0;
  for (int f = 0; f < config.frames; ++f) {
    if (f > 0) sim.step();
    const Camera cam = Camera::at(sim.ego());
    const auto& agents = sim.agents();
    Frame fr = render_frame(city, cam, agents, config.flow);

    // labels of the visible objects, painter's-order visible extent as the box
    const EgoFacts ego = sim.ego_facts();
    std::vector<std::pair<int, std::string>> rows;
    std::vector<VisibleObject> annotated;  // what the simulated detector is shown
    for (const DrawnObject& d : fr.objects) {
      const Agent& a = agents[d.agent];
      if (d.visible_px < config.min_visible_px || d.y2 - d.y1 < config.min_box_height_px || d.x2 - d.x1 < 3) continue;
      if (d.visible_px < config.min_visible_fraction * d.full_area) continue;
      const ObjectFacts facts = sim.facts(a);
      const LabelDecision dec = decide_label(facts, ego, config.rules);
      LabelRecord rec{f, a.id, dec.label, dec.rule, a.kind, false, dec.matched,
                      counterfactual_labels(facts, ego, config.rules)};
      if (config.label_noise > 0 &&
          unit(hash3(static_cast<uint64_t>(config.seed) ^ 0x7015e, uint64_t(index) * 1000003 + uint64_t(f), uint64_t(a.id))) <
              config.label_noise) {
        rec.label = 1 - rec.label;
        rec.flipped = true;
      }
      sum.labels.push_back(rec);
      char line[96];
      std::snprintf(line, sizeof line, "%d %d %d %d %d %d %d\n", f, a.id, d.x1, d.y1, d.x2, d.y2, rec.label);
      rows.emplace_back(a.id, line);
      annotated.push_back({a.id, data::Box{float(d.x1), float(d.y1), float(d.x2), float(d.y2)},
                           d.full_area > 0 ? std::min(1.0, d.visible_px / d.full_area) : 1.0});
    }
    std::sort(rows.begin(), rows.end());
    for (const auto& r : rows) annotations += r.second;
    if (detector) {
      const auto found = detector->detect(f, std::move(annotated));
      detections.insert(detections.end(), found.begin(), found.end());
    }

    // turning statistics
    const double yaw = ego.yaw_rate_deg_s;
    run_left = yaw > config.rules.beta_deg_s ? run_left + 1 : 0;
    run_right = yaw < -config.rules.beta_deg_s ? run_right + 1 : 0;
    sum.longest_left_turn = std::max(sum.longest_left_turn, run_left);
    sum.longest_right_turn = std::max(sum.longest_right_turn, run_right);
    if (std::abs(yaw) <= config.rules.beta_deg_s) ++sum.straight_frames;

    // files of the frame
    write_frame_file(image_dir + "/" + frame_name(f, ".png"), encode_png(fr.colour, config.png_compression, image_dir));
    write_frame_file(oxts_dir + "/" + frame_name(f, ".txt"), format_oxts(sim.ego(), oxts_noise));
    if (config.semantic)
      write_frame_file(semantic_dir + "/" + frame_name(f, ".png"), encode_png(fr.semantic, config.png_compression, semantic_dir));
    if (config.lanes)
      write_frame_file(lanes_dir + "/" + frame_name(f, ".lines.txt"), lanes_text(project_lanes(city, cam, sim.ego_road())));
    if (config.flow) {
      std::vector<int> ids(agents.size());
      for (size_t i = 0; i < agents.size(); ++i) ids[i] = agents[i].id;
      if (f > 0) {
        std::vector<const Pose*> next(prev_ids.size(), nullptr);
        for (size_t i = 0; i < prev_ids.size(); ++i)
          for (size_t j = 0; j < ids.size(); ++j)
            if (ids[j] == prev_ids[i]) next[i] = &fr.agent_poses[j];
        write_frame_file(flow_dir + "/" + frame_name(f, ".flo"), encode_flo(true_flow(prev, cam, next)));
      }
      prev_ids = std::move(ids);
    }
    const double t = start + f * DriveSim::kFrameDt + 0.002 * (unit(hash3(base, 5, uint64_t(f))) - 0.5);
    image_times += format_timestamp(t) + "\n";
    oxts_times += format_timestamp(t + 0.0027 + 0.0004 * unit(hash3(base, 6, uint64_t(f)))) + "\n";

    if (std::find(preview_frames.begin(), preview_frames.end(), f) != preview_frames.end()) {
      cv::Mat img = fr.colour.clone();
      for (const auto& rec : sum.labels) {
        if (rec.frame != f) continue;
        for (const DrawnObject& d : fr.objects)
          if (agents[d.agent].id == rec.obj_id)
            cv::rectangle(img, {d.x1, d.y1}, {d.x2 - 1, d.y2 - 1},
                          rec.label ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 220, 0), 2);
      }
      char text[96];
      std::snprintf(text, sizeof text, "drive %s frame %d  wu %+.1f deg/s", sum.id.c_str(), f, yaw);
      cv::putText(img, text, {8, 26}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
      cv::putText(img, text, {8, 26}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
      PreviewTile tile{index, f, {}};
      cv::resize(img, tile.image, {}, 0.5, 0.5, cv::INTER_AREA);
      result.tiles.push_back(std::move(tile));
    }
    if (config.flow) prev = std::move(fr);
    on_frame();
  }
  atomic_write(out + "/annotations/toi/" + sum.id + ".txt", annotations);
  atomic_write(out + "/annotations/rules/" + sum.id + ".txt", data::format_rule_labels(rule_labels(sum.labels)));
  if (detector) atomic_write(out + "/detections/" + sum.id + ".txt", data::mot_detection_rows(detections));
  atomic_write(raw + "/image_02/timestamps.txt", image_times);
  atomic_write(raw + "/oxts/timestamps.txt", oxts_times);
  return result;
}

void write_calibration(const std::string& out) {
  const Camera c;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "calib_time: 09-Jan-2012 13:57:47\n"
                "S_rect_02: %.6e %.6e\n"
                "P_rect_02: %.6e 0.000000e+00 %.6e 0.000000e+00 0.000000e+00 %.6e %.6e 0.000000e+00 "
                "0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n",
                double(c.width), double(c.height), c.f, c.cx, c.f, c.cy);
  atomic_write(out + "/raw/2011_09_26/calib_cam_to_cam.txt", buf);
}

void write_preview(const std::string& path, std::vector<PreviewTile> tiles) {
  if (tiles.empty()) return;
  std::sort(tiles.begin(), tiles.end(), [](const auto& a, const auto& b) {
    return a.drive != b.drive ? a.drive < b.drive : a.frame < b.frame;
  });
  const int cols = 4, tw = tiles[0].image.cols, th = tiles[0].image.rows;
  const int rows = (static_cast<int>(tiles.size()) + cols - 1) / cols;
  cv::Mat sheet(rows * (th + 4) + 4, cols * (tw + 4) + 4, CV_8UC3, cv::Scalar(40, 40, 40));
  for (size_t i = 0; i < tiles.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    tiles[i].image.copyTo(sheet(cv::Rect(4 + c * (tw + 4), 4 + r * (th + 4), tw, th)));
  }
  atomic_write(path, encode_png(sheet, 3, path));
}

}  // namespace

SynthStats summarize(const std::vector<DriveSummary>& drives) {
  SynthStats s;
  s.drives = static_cast<int>(drives.size());
  for (const auto& d : drives) {
    s.frames += d.frames;
    for (const auto& l : d.labels) {
      ++s.labels;
      s.important += l.label;
      s.flipped += l.flipped;
      auto& r = s.rules[static_cast<int>(l.rule)];
      ++r.decided;
      r.important += l.label;
      auto& k = s.kinds[static_cast<int>(l.kind)];
      ++k.decided;
      k.important += l.label;
    }
    s.straight_frames += d.straight_frames;
    s.drives_with_left_turn += d.longest_left_turn >= 16;
    s.drives_with_right_turn += d.longest_right_turn >= 16;
  }
  s.per_drive = drives;
  return s;
}

std::string stats_text(const SynthStats& s) {
  std::string out;
  char buf[256];
  auto pct = [](int64_t a, int64_t b) { return b ? 100.0 * double(a) / double(b) : 0.0; };
  std::snprintf(buf, sizeof buf, "synthetic set: %d drives, %d frames, %lld labels, %lld important (%.1f %%)\n",
                s.drives, s.frames, (long long)s.labels, (long long)s.important, pct(s.important, s.labels));
  out += buf;
  if (s.flipped) {
    std::snprintf(buf, sizeof buf, "label noise: %lld labels flipped (%.2f %%)\n", (long long)s.flipped, pct(s.flipped, s.labels));
    out += buf;
  }
  out += "rule               decided  important  important %  share of important\n";
  for (int r = 0; r < kNumRules; ++r) {
    const auto& c = s.rules[r];
    std::snprintf(buf, sizeof buf, "%-18s %7lld  %9lld  %10.1f  %17.1f %%\n", rule_name(static_cast<Rule>(r)),
                  (long long)c.decided, (long long)c.important, pct(c.important, c.decided), pct(c.important, s.important));
    out += buf;
  }
  out += "class              labels   important  important %\n";
  for (int k = 0; k < 5; ++k) {
    const auto& c = s.kinds[k];
    std::snprintf(buf, sizeof buf, "%-18s %7lld  %9lld  %10.1f\n", kind_name(static_cast<ObjectKind>(k)),
                  (long long)c.decided, (long long)c.important, pct(c.important, c.decided));
    out += buf;
  }
  std::snprintf(buf, sizeof buf,
                "ego: %.1f %% of frames straight (|wu| <= beta); drives with a left turn >= 16 frames: %d/%d, "
                "right turn: %d/%d\n",
                pct(s.straight_frames, s.frames), s.drives_with_left_turn, s.drives, s.drives_with_right_turn, s.drives);
  out += buf;
  if (s.seconds > 0) {
    std::snprintf(buf, sizeof buf, "generated in %.1f s (%.1f frames/s)\n", s.seconds, s.frames / s.seconds);
    out += buf;
  }
  return out;
}

std::string stats_json(const SynthStats& s) {
  nlohmann::ordered_json j;
  j["drives"] = s.drives;
  j["frames"] = s.frames;
  j["labels"] = s.labels;
  j["important"] = s.important;
  j["important_fraction"] = s.labels ? double(s.important) / double(s.labels) : 0.0;
  j["flipped"] = s.flipped;
  for (int r = 0; r < kNumRules; ++r) {
    const auto& c = s.rules[r];
    j["rules"][rule_name(static_cast<Rule>(r))] = {
        {"decided", c.decided},
        {"important", c.important},
        {"share_of_important", s.important ? double(c.important) / double(s.important) : 0.0}};
  }
  for (int k = 0; k < 5; ++k)
    j["classes"][kind_name(static_cast<ObjectKind>(k))] = {{"labels", s.kinds[k].decided},
                                                            {"important", s.kinds[k].important}};
  j["straight_frames"] = s.straight_frames;
  j["drives_with_left_turn"] = s.drives_with_left_turn;
  j["drives_with_right_turn"] = s.drives_with_right_turn;
  if (s.seconds > 0) j["seconds"] = s.seconds;
  return j.dump(2) + "\n";
}

SynthStats generate(const SynthConfig& config, const std::string& out_dir, const GenerateOptions& options) {
  if (config.drives < 1 || config.drives > 9999) throw Error("synth.drives", 0, "expected 1..9999 drives");
  if (config.frames < 1) throw Error("synth.frames", 0, "expected at least 1 frame");
  if (config.label_noise < 0 || config.label_noise > 0.5) throw Error("synth.label_noise", 0, "expected 0..0.5");
  if (config.png_compression < 0 || config.png_compression > 9) throw Error("synth.png_compression", 0, "expected 0..9");
  Scenarios::from_names(config.scenarios);  // validates the names
  check_detection_config(config.detections);
  const auto t0 = std::chrono::steady_clock::now();
  make_dirs(out_dir + "/annotations/toi");
  make_dirs(out_dir + "/annotations/rules");
  if (config.detections.enabled) make_dirs(out_dir + "/detections");
  write_calibration(out_dir);

  // preview frames: up to 16 tiles spread over the first drives
  std::vector<std::vector<int>> preview(config.drives);
  if (options.preview) {
    const int used = std::min(config.drives, kPreviewTiles);
    const int per = std::max(1, kPreviewTiles / used);
    for (int d = 0; d < used; ++d)
      for (int k = 0; k < per; ++k) preview[d].push_back(static_cast<int>(config.frames * (k + 0.5) / per));
  }

  std::vector<DriveOutput> outputs(config.drives);
  std::atomic<int> next{0};
  std::mutex mutex;
  std::exception_ptr failure;
  ProgressBar bar("synth", int64_t(config.drives) * config.frames, "frames", options.progress);
  auto on_frame = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    bar.advance();
  };
  auto worker = [&] {
    for (;;) {
      const int d = next++;
      if (d >= config.drives) return;
      try {
        outputs[d] = run_drive(config, out_dir, d, preview[d], on_frame);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = config.drives;
      }
    }
  };
  const int threads = std::max(1, std::min(config.threads, config.drives));
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  bar.finish();
  if (failure) std::rethrow_exception(failure);

  std::vector<DriveSummary> summaries;
  std::vector<PreviewTile> tiles;
  for (auto& o : outputs) {
    summaries.push_back(o.summary);
    for (auto& t : o.tiles) tiles.push_back(std::move(t));
  }
  SynthStats stats = summarize(summaries);
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // label provenance: per drive, [frame, obj_id, label, rule, class, flipped]
  nlohmann::ordered_json j;
  j["seed"] = config.seed;
  j["label_noise"] = config.label_noise;
  j["row_format"] = {"frame", "obj_id", "label", "rule", "class", "noise_flipped"};
  SynthStats timeless = stats;  // the file is deterministic: no wall time in it
  timeless.seconds = 0;
  j["stats"] = nlohmann::ordered_json::parse(stats_json(timeless));
  for (const auto& d : summaries) {
    auto& rows = j["drives"][d.id];
    rows = nlohmann::ordered_json::array();
    for (const auto& l : d.labels)
      rows.push_back({l.frame, l.obj_id, l.label, rule_name(l.rule), kind_name(l.kind), l.flipped ? 1 : 0});
  }
  atomic_write(out_dir + "/synth_labels.json", j.dump() + "\n");
  if (options.preview) write_preview(out_dir + "/preview.png", std::move(tiles));
  return stats;
}

}  // namespace toi::synth
