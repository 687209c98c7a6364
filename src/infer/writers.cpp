#include "infer/writers.h"

#include <nlohmann/json.hpp>

#include <cstdio>

#include "core/fs.h"

namespace toi::infer {

std::string intention_name(int intention) {
  return intention > 0 ? "left" : intention < 0 ? "right" : "straight";
}

namespace {

// Shortest text that reads back as the same float.
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// What the contributions of these frames are of (the first frame that names them; one model
// writes them all).
const std::vector<std::string>& reason_names(const std::vector<FrameResult>& frames) {
  static const std::vector<std::string> none;
  for (const auto& f : frames)
    if (!f.reason_names.empty()) return f.reason_names;
  return none;
}

}  // namespace

std::string to_jsonl(const std::vector<FrameResult>& frames) {
  std::string out;
  for (const auto& f : frames)
    for (const auto& o : f.objects) {
      nlohmann::json j;
      j["frame"] = f.frame;
      j["obj_id"] = o.track_id;
      j["box"] = {o.box.x1, o.box.y1, o.box.x2, o.box.y2};
      j["score"] = o.score;
      j["important"] = o.important;
      j["gate_p"] = o.gate_p < 0 ? nlohmann::json() : nlohmann::json(o.gate_p);
      j["gate_pc"] = o.gate_pc < 0 ? nlohmann::json() : nlohmann::json(o.gate_pc);
      j["intention"] = intention_name(f.intention);
      j["yaw_rate_deg_s"] = f.yaw_rate_deg_s;
      j["label"] = o.label < 0 ? nlohmann::json() : nlohmann::json(o.label);
      j["reason"] = o.reason.empty() ? nlohmann::json() : nlohmann::json(o.reason);
      if (!o.contributions.empty()) {
        nlohmann::json c = nlohmann::json::object();
        for (size_t k = 0; k < o.contributions.size() && k < f.reason_names.size(); ++k)
          c[f.reason_names[k]] = o.contributions[k];
        j["contributions"] = c;
      }
      out += j.dump();
      out += '\n';
    }
  return out;
}

std::string to_csv(const std::vector<FrameResult>& frames) {
  const std::vector<std::string>& names = reason_names(frames);
  std::string out = "frame,obj_id,x1,y1,x2,y2,score,important,gate_p,gate_pc,intention,yaw_rate_deg_s,label,reason";
  for (const auto& n : names) out += ",contrib_" + n;
  out += "\n";
  for (const auto& f : frames)
    for (const auto& o : f.objects) {
      out += std::to_string(f.frame) + "," + std::to_string(o.track_id) + "," + number(o.box.x1) + "," +
             number(o.box.y1) + "," + number(o.box.x2) + "," + number(o.box.y2) + "," + number(o.score) +
             "," + (o.important ? "1" : "0") + "," + (o.gate_p < 0 ? "" : number(o.gate_p)) + "," +
             (o.gate_pc < 0 ? "" : number(o.gate_pc)) + "," + intention_name(f.intention) + "," +
             number(f.yaw_rate_deg_s) + "," + (o.label < 0 ? "" : std::to_string(o.label)) + "," + o.reason;
      for (size_t k = 0; k < names.size(); ++k) out += "," + (k < o.contributions.size() ? number(o.contributions[k]) : "");
      out += "\n";
    }
  return out;
}

void write_jsonl(const std::string& path, const std::vector<FrameResult>& frames) {
  atomic_write(path, to_jsonl(frames));
}

void write_csv(const std::string& path, const std::vector<FrameResult>& frames) {
  atomic_write(path, to_csv(frames));
}

}  // namespace toi::infer
