#include "prep/prepare.h"

#include <atomic>
#include <exception>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/fs.h"
#include "core/progress.h"
#include "core/text.h"
#include "data/dataset.h"
#include "data/parsers.h"
#include "prep/flow.h"
#include "prep/lanes.h"
#include "prep/manifest.h"

#ifndef TOI_VERSION
#define TOI_VERSION "unknown"
#endif

namespace toi::prep {
namespace {

using nlohmann::json;
using detail::frame_name;
using detail::relative_path;

std::string absolute(const std::string& p) {
  return p.empty() ? p : std::filesystem::absolute(p).lexically_normal().string();
}

// The source spec "kind:PATH" -> PATH (empty when the spec is not of that kind).
std::string spec_path(const std::string& spec, const std::string& kind) {
  const std::string prefix = kind + ":";
  return spec.rfind(prefix, 0) == 0 ? spec.substr(prefix.size()) : std::string();
}

// Every field of a config struct as JSON, through its visit() (the same list YAML uses).
struct JsonVisitor {
  json& j;
  void field(const char* name, const std::string& v, const char*) { j[name] = v; }
  void field(const char* name, int v, const char*) { j[name] = v; }
  void field(const char* name, double v, const char*) { j[name] = v; }
  void field(const char* name, bool v, const char*) { j[name] = v; }
  void choice(const char* name, const std::string& v, const Choices&, const char*) { j[name] = v; }
  template <class S>
  void section(const char* name, S& s) {
    json sub = json::object();
    JsonVisitor inner{sub};
    s.visit(inner);
    j[name] = sub;
  }
};

template <class C>
json to_json_config(C config) {
  json j = json::object();
  JsonVisitor v{j};
  config.visit(v);
  return j;
}

struct Entry {
  std::string kind;
  std::vector<std::string> sources;
  std::string source_hash;  // detail::source_hash(sources, salt)
  std::string salt;
};

struct DrivePlan {
  data::Drive drive;
  std::vector<int> frames;     // needed frames, sorted
  std::vector<int> annotated;  // annotated frames (subset of frames)
  int width = 0, height = 0;   // of the raw images
};

class Preparer {
 public:
  Preparer(const PrepareRequest& request, const PrepConfig& prep, const data::DataConfig& data,
           const PrepareHooks& hooks)
      : request_(request), prep_(prep), data_(data), hooks_(hooks) {}

  PrepareSummary run() {
    validate_config();
    plan_drives();
    params_ = {{"rgb", hash_json({{"input_size", prep_.input_size}})},
               {"flow", hash_json({{"input_size", prep_.input_size}, {"flow", to_json_config(prep_.flow)}})},
               {"semantic", hash_json({{"input_size", prep_.input_size},
                                       {"source", semantic_identity_},
                                       {"size_mismatch", prep_.semantic_size_mismatch}})},
               {"lanes", hash_json({{"source", prep_.lanes}, {"lane", to_json_config(prep_.lane)}})}};
    load_previous();
    build_manifest_header();
    remove_leftover_temporaries();

    std::vector<std::function<void()>> tasks;
    for (size_t d = 0; d < plans_.size(); ++d) tasks.push_back([this, d] { lanes_task(plans_[d]); });
    for (size_t d = 0; d < plans_.size(); ++d)
      for (int f : plans_[d].frames) tasks.push_back([this, d, f] { frame_task(plans_[d], f); });

    ProgressBar bar("prepare", int64_t(tasks.size()), "tasks", hooks_.progress);
    std::atomic<size_t> next{0};
    std::atomic<int64_t> done{0};
    std::atomic<bool> stop{false};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto worker = [&] {
      while (!stop) {
        const size_t i = next++;
        if (i >= tasks.size()) return;
        try {
          tasks[i]();
          const int64_t n = ++done;
          {
            std::lock_guard<std::mutex> lock(mutex_);
            bar.advance();
            if (hooks_.manifest_flush_every > 0 && n % hooks_.manifest_flush_every == 0)
              write_manifest_locked(false);
          }
          if (hooks_.on_task_done) hooks_.on_task_done(n);
        } catch (...) {
          std::lock_guard<std::mutex> lock(failure_mutex);
          if (!failure) failure = std::current_exception();
          stop = true;
        }
      }
    };
    // Frames are the unit of parallelism: OpenCV's own thread pool is switched off meanwhile, so
    // that results do not depend on how OpenCV splits work between concurrent calls.
    const int threads = std::max(1, prep_.threads);
    struct OpenCvThreads {
      int saved = cv::getNumThreads();
      OpenCvThreads() { cv::setNumThreads(1); }
      ~OpenCvThreads() { cv::setNumThreads(saved); }
    } opencv_threads;
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!failure) {
        write_manifest_locked(true);
      } else {
        // Record what was finished so that the next run resumes from it; when even that fails
        // (a full disk), the first error is the one to report: the previous manifest stays.
        try {
          write_manifest_locked(false);
        } catch (const std::exception& e) {
          spdlog::warn("prepare: cannot record the progress of the failed run ({})", e.what());
        }
      }
    }
    if (failure) std::rethrow_exception(failure);
    bar.finish();
    return summary_;
  }

 private:
  static std::string hash_json(const json& j) { return fnv1a_hex(j.dump()); }

  void validate_config() {
    if (prep_.input_size < 16) throw Error("prep.input_size must be >= 16, got " + std::to_string(prep_.input_size));
    if (request_.out_dir.empty()) throw Error("prepare: --out CACHE is required");
    FlowEstimator check(prep_.flow, prep_.input_size);  // throws on bad method/preset
    (void)check;
    semantic_identity_ = prep_.semantic;
    if (prep_.semantic == "none") {
    } else if (!(semantic_dir_ = spec_path(prep_.semantic, "png")).empty()) {
      if (!std::filesystem::is_directory(semantic_dir_))
        throw Error(semantic_dir_, 0, "prep.semantic png:DIR: folder not found");
      semantic_identity_ = "png:" + absolute(semantic_dir_);
    } else if (const std::string file = spec_path(prep_.semantic, "torchscript"); !file.empty()) {
      if (!hooks_.make_segmenter)
        throw Error("prep.semantic torchscript:FILE needs the TorchScript segmenter (toi_prep_torch)");
      semantic_model_ = hooks_.make_segmenter(file, std::max(1, prep_.threads));
      semantic_identity_ = semantic_model_->describe();
    } else {
      throw Error("prep.semantic: '" + prep_.semantic + "' is not none | png:DIR | torchscript:FILE");
    }
    if (prep_.lanes == "detect") {
    } else if (!(culane_dir_ = spec_path(prep_.lanes, "culane")).empty()) {
      if (!std::filesystem::is_directory(culane_dir_))
        throw Error(culane_dir_, 0, "prep.lanes culane:DIR: folder not found");
    } else {
      throw Error("prep.lanes: '" + prep_.lanes + "' is not detect | culane:DIR");
    }
  }

  void plan_drives() {
    const auto drives = data::load_drives(request_.annotations_dir, request_.raw_dir, data_);
    const int T = std::max(1, data_.clip_length);
    for (const auto& drive : drives) {
      if (drive.raw_dir.empty()) {
        spdlog::warn("prepare: drive {} has no image folder under --raw '{}': skipped", drive.id,
                     request_.raw_dir);
        continue;
      }
      DrivePlan plan;
      plan.drive = drive;
      std::set<int> frames;
      for (int t : drive.annotated_frames()) {
        const std::string image = drive.image_path(t);
        if (!file_exists(image))
          throw Error(image, 0, "annotated frame " + std::to_string(t) + " of drive " + drive.id +
                                    " has no image (missing frame)");
        plan.annotated.push_back(t);
        for (int f = std::max(0, t - T + 1); f <= t; ++f) frames.insert(f);
      }
      plan.frames.assign(frames.begin(), frames.end());
      if (plan.frames.empty()) continue;
      cv::Mat first = read_rgb(drive.image_path(plan.frames.front()));
      plan.width = first.cols;
      plan.height = first.rows;
      plans_.push_back(std::move(plan));
    }
    if (plans_.empty())
      throw Error(request_.raw_dir, 0, "no drive of --annotations has images under --raw (nothing to prepare)");
    keep_shard();
    for (const auto& p : plans_) summary_.frames += int64_t(p.frames.size());
  }

  // --shard I/N: the drives at positions I, I + N, ... of the plan.
  void keep_shard() {
    const int n = request_.shard_count, i = request_.shard_index;
    if (n <= 1) return;
    if (i < 0 || i >= n) throw Error("prepare --shard " + std::to_string(i) + "/" + std::to_string(n) + ": expected 0 <= I < N");
    std::vector<DrivePlan> mine;
    for (size_t k = 0; k < plans_.size(); ++k)
      if (static_cast<int>(k % static_cast<size_t>(n)) == i) mine.push_back(std::move(plans_[k]));
    if (mine.empty())
      throw Error("prepare --shard " + std::to_string(i) + "/" + std::to_string(n) + ": only " +
                  std::to_string(plans_.size()) + " drive(s) have images, this shard has none");
    plans_ = std::move(mine);
  }

  void load_previous() {
    try {
      if (file_exists(request_.out_dir + "/manifest.json"))
        previous_ = detail::read_manifest(request_.out_dir).at("files");
    } catch (const Error& e) {
      spdlog::warn("prepare: ignoring the previous manifest ({}); everything is recomputed", e.what());
      previous_ = json::object();
    }
  }

  void build_manifest_header() {
    json drives = json::object();
    std::set<std::string> needed;
    for (const auto& p : plans_) {
      drives[p.drive.id] = {{"frames", p.frames}, {"annotated", p.annotated},
                            {"image_width", p.width}, {"image_height", p.height}};
      needed.insert(relative_path(p.drive.id, "lanes"));
      for (int f : p.frames) {
        needed.insert(relative_path(p.drive.id, "rgb", f));
        needed.insert(relative_path(p.drive.id, "flow", f));
      }
      if (prep_.semantic != "none")
        for (int f : p.annotated) needed.insert(relative_path(p.drive.id, "semantic", f));
    }
    json run = {{"input_size", prep_.input_size},
                {"raw_dir", absolute(request_.raw_dir)},
                {"annotations_dir", absolute(request_.annotations_dir)},
                {"clip_length", data_.clip_length},
                {"format", data_.format},
                {"flow", to_json_config(prep_.flow)},
                {"semantic", prep_.semantic},
                {"semantic_identity", semantic_identity_},
                {"semantic_size_mismatch", prep_.semantic_size_mismatch},
                {"lanes", prep_.lanes},
                {"lane", to_json_config(prep_.lane)}};
    json files = json::object();
    if (previous_.is_object())
      for (const auto& [rel, e] : previous_.items())
        if (needed.count(rel)) files[rel] = e;  // claims, re-verified before use
    manifest_ = {{"format", detail::kManifestFormat}, {"toi_version", TOI_VERSION},
                 {"complete", false},  {"run", run},
                 {"params", params_},  {"drives", drives},
                 {"files", files}};
    if (request_.shard_count > 1)
      manifest_["shard"] = std::to_string(request_.shard_index) + "/" + std::to_string(request_.shard_count);
  }

  // A killed run can leave atomic_write's temporaries (never a half-written final file).
  void remove_leftover_temporaries() {
    if (!std::filesystem::is_directory(request_.out_dir)) return;
    std::vector<std::filesystem::path> stale;
    for (const auto& e : std::filesystem::recursive_directory_iterator(request_.out_dir))
      if (e.is_regular_file() && detail::is_leftover_temporary(e.path().filename().string()))
        stale.push_back(e.path());
    for (const auto& p : stale) std::filesystem::remove(p);
  }

  void write_manifest_locked(bool complete) {
    manifest_["complete"] = complete;
    atomic_write(request_.out_dir + "/manifest.json", manifest_.dump(1));
  }

  // True when `rel` exists with the manifest's content hash, parameters and source hash.
  bool valid(const std::string& rel, const Entry& e) {
    json claim;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!previous_.is_object() || !previous_.contains(rel)) return false;
      claim = previous_.at(rel);
    }
    const std::string path = request_.out_dir + "/" + rel;
    try {
      if (claim.value("kind", "") != e.kind || claim.value("params", "") != params_.at(e.kind).get<std::string>() ||
          claim.value("source_hash", "") != e.source_hash || !file_exists(path))
        return false;
      return fnv1a_hex(read_file(path)) == claim.value("hash", "");
    } catch (const std::exception&) {
      return false;
    }
  }

  void record(const std::string& rel, const Entry& e, const std::string& bytes, bool computed) {
    json entry = {{"kind", e.kind},
                  {"hash", fnv1a_hex(bytes)},
                  {"params", params_.at(e.kind)},
                  {"sources", e.sources},
                  {"source_hash", e.source_hash}};
    if (!e.salt.empty()) entry["salt"] = e.salt;
    std::lock_guard<std::mutex> lock(mutex_);
    manifest_["files"][rel] = entry;
    (computed ? summary_.computed : summary_.skipped) += 1;
  }

  void keep(const std::string& rel) {
    std::lock_guard<std::mutex> lock(mutex_);
    manifest_["files"][rel] = previous_.at(rel);
    summary_.skipped += 1;
  }

  void write(const std::string& rel, const Entry& e, const std::string& bytes) {
    atomic_write(request_.out_dir + "/" + rel, bytes);
    record(rel, e, bytes, true);
  }

  // Flow estimators are not thread-safe: each task borrows one from a pool.
  cv::Mat compute_flow_image(const cv::Mat& prev, const cv::Mat& next) {
    std::unique_ptr<FlowEstimator> estimator;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!estimators_.empty()) {
        estimator = std::move(estimators_.back());
        estimators_.pop_back();
      }
    }
    if (!estimator) estimator = std::make_unique<FlowEstimator>(prep_.flow, prep_.input_size);
    cv::Mat m = estimator->compute_image(prev, next);
    std::lock_guard<std::mutex> lock(mutex_);
    estimators_.push_back(std::move(estimator));
    return m;
  }

  void frame_task(const DrivePlan& plan, int f) {
    const auto& drive = plan.drive;
    const std::string image = absolute(drive.image_path(f));
    const std::string image_bytes = read_file(image);
    const std::string image_hash = fnv1a_hex(image_bytes);
    cv::Mat frame, small;
    auto small_frame = [&]() -> const cv::Mat& {
      if (small.empty()) {
        frame = decode_rgb(image_bytes, image);
        small = resize_frame(frame, prep_.input_size);
      }
      return small;
    };

    // V
    const Entry rgb{"rgb", {image}, image_hash};
    const std::string rgb_rel = relative_path(drive.id, "rgb", f);
    if (valid(rgb_rel, rgb)) keep(rgb_rel);
    else write(rgb_rel, rgb, encode_png(small_frame()));

    // M: t-1 -> t; frame 0 has zero flow (a black image).
    Entry flow{"flow", {image}, image_hash};
    std::string prev_image, prev_bytes;
    if (f > 0) {
      prev_image = absolute(drive.image_path(f - 1));
      if (!file_exists(prev_image))
        throw Error(prev_image, 0, "frame " + std::to_string(f - 1) + " of drive " + drive.id +
                                       " is missing (flow of frame " + std::to_string(f) + " needs it)");
      prev_bytes = read_file(prev_image);
      flow.sources = {prev_image, image};
      flow.source_hash = fnv1a_hex(fnv1a_hex(prev_bytes) + image_hash);
    }
    const std::string flow_rel = relative_path(drive.id, "flow", f);
    if (valid(flow_rel, flow)) {
      keep(flow_rel);
    } else {
      cv::Mat m;
      if (f == 0) {
        m = encode_flow(cv::Mat(prep_.input_size, prep_.input_size, CV_32FC2, cv::Scalar(0, 0)),
                        prep_.flow.max_magnitude);
      } else {
        const cv::Mat prev = resize_frame(decode_rgb(prev_bytes, prev_image), prep_.input_size);
        m = compute_flow_image(prev, small_frame());
      }
      write(flow_rel, flow, encode_png(m));
    }

    // G of annotated frames.
    if (prep_.semantic == "none" || !std::binary_search(plan.annotated.begin(), plan.annotated.end(), f))
      return;
    const std::string sem_rel = relative_path(drive.id, "semantic", f);
    Entry sem{"semantic", {image}, image_hash};
    std::string label_path;
    if (!semantic_dir_.empty()) {
      label_path = absolute(semantic_dir_ + "/" + drive.id + "/" + frame_name(f) + ".png");
      if (!file_exists(label_path))
        throw Error(label_path, 0, "semantic label map of drive " + drive.id + " frame " +
                                       std::to_string(f) + " not found (missing frame)");
      sem.sources = {label_path};
      sem.source_hash = fnv1a_hex(read_file(label_path));
    }
    if (valid(sem_rel, sem)) {
      keep(sem_rel);
      return;
    }
    cv::Mat labels;
    if (!semantic_dir_.empty()) {
      bool resized = false;
      labels = read_label_png(label_path, plan.width, plan.height, prep_, &resized);
      if (resized) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (warned_size_.insert(drive.id).second)
          spdlog::warn("prepare: {}: label map size differs from the frame's {}x{}; resized (nearest)",
                       label_path, plan.width, plan.height);
      }
    } else {
      small_frame();
      labels = semantic_model_->segment(frame);
    }
    cv::Mat coloured = colour_labels(labels, label_path.empty() ? semantic_identity_ : label_path);
    cv::Mat out;
    cv::resize(coloured, out, cv::Size(prep_.input_size, prep_.input_size), 0, 0, cv::INTER_NEAREST);
    write(sem_rel, sem, encode_png(out));
  }

  void lanes_task(const DrivePlan& plan) {
    const auto& drive = plan.drive;
    const std::string rel = relative_path(drive.id, "lanes");
    Entry e{"lanes", {}, ""};
    std::vector<std::string> lane_files(plan.frames.size());
    for (size_t i = 0; i < plan.frames.size(); ++i) {
      const int f = plan.frames[i];
      if (culane_dir_.empty()) {
        e.sources.push_back(absolute(drive.image_path(f)));
        continue;
      }
      const std::string p = absolute(culane_dir_ + "/" + drive.id + "/" + frame_name(f) + ".lines.txt");
      if (!file_exists(p)) {
        if (prep_.lane.missing == "error")
          throw Error(p, 0, "lane file of drive " + drive.id + " frame " + std::to_string(f) +
                                " not found (missing frame; prep.lane.missing=empty reads it as no lanes)");
        continue;
      }
      lane_files[i] = p;
      e.sources.push_back(p);
    }
    std::string frames_list;
    for (int f : plan.frames) frames_list += std::to_string(f) + ",";
    e.salt = frames_list;
    e.source_hash = detail::source_hash(e.sources, e.salt);
    if (valid(rel, e)) {
      keep(rel);
      return;
    }
    json frames = json::object();
    LaneDetector detector(prep_.lane);
    int previous = -2;
    for (size_t i = 0; i < plan.frames.size(); ++i) {
      const int f = plan.frames[i];
      FrameLanes lanes;
      if (culane_dir_.empty()) {
        if (f != previous + 1) detector.reset();  // smoothing only across consecutive frames
        lanes = detector.detect(read_rgb(drive.image_path(f)));
      } else if (!lane_files[i].empty()) {
        lanes = lanes_from_culane(data::parse_culane_lines(read_file(lane_files[i]), lane_files[i]),
                                  plan.width, plan.height, prep_.lane);
      }
      previous = f;
      frames[std::to_string(f)] = detail::lanes_to_json(lanes);
    }
    const json doc = {{"drive", drive.id}, {"source", prep_.lanes}, {"frames", frames}};
    write(rel, e, doc.dump());
  }

  PrepareRequest request_;
  PrepConfig prep_;
  data::DataConfig data_;
  PrepareHooks hooks_;
  std::vector<DrivePlan> plans_;
  std::string semantic_dir_, culane_dir_, semantic_identity_;
  std::unique_ptr<Segmenter> semantic_model_;
  json params_, previous_, manifest_;
  std::set<std::string> warned_size_;
  std::vector<std::unique_ptr<FlowEstimator>> estimators_;
  std::mutex mutex_;
  PrepareSummary summary_;
};

}  // namespace

PrepareSummary prepare(const PrepareRequest& request, const PrepConfig& prep,
                       const data::DataConfig& data, const PrepareHooks& hooks) {
  return Preparer(request, prep, data, hooks).run();
}

std::pair<int, int> parse_shard(const std::string& spec) {
  const auto slash = spec.find('/');
  int i = -1, n = 0;
  try {
    size_t end_i = 0, end_n = 0;
    if (slash != std::string::npos) {
      i = std::stoi(spec.substr(0, slash), &end_i);
      n = std::stoi(spec.substr(slash + 1), &end_n);
      if (end_i != slash || end_n != spec.size() - slash - 1) n = 0;
    }
  } catch (const std::exception&) {
    n = 0;
  }
  if (n < 1 || i < 0 || i >= n)
    throw Error("prepare --shard '" + spec + "': expected I/N with 0 <= I < N (e.g. 0/2 and 1/2)");
  return {i, n};
}

namespace {

// The shards' manifests: one of each index of one N, the same settings, all complete.
void check_shard_set(const std::vector<json>& manifests, const std::vector<std::string>& dirs) {
  std::set<int> indices;
  int count = 0;
  for (size_t k = 0; k < manifests.size(); ++k) {
    const std::string origin = dirs[k] + "/manifest.json";
    const json& m = manifests[k];
    if (!m.contains("shard"))
      throw Error(origin, 0, "not a shard (prepared without --shard I/N)");
    const auto [i, n] = parse_shard(m.at("shard").get<std::string>());
    if (k == 0) count = n;
    if (n != count || !indices.insert(i).second)
      throw Error(origin, 0, "shard " + m.at("shard").get<std::string>() + " does not fit the others (" +
                                 "each of 0/" + std::to_string(count) + " .. " + std::to_string(count - 1) +
                                 "/" + std::to_string(count) + " exactly once)");
    if (!m.value("complete", false))
      throw Error(origin, 0, "the shard is incomplete (its `toi prepare --shard` did not finish; run it again)");
    for (const char* key : {"toi_version", "run", "params"})
      if (m.at(key) != manifests[0].at(key))
        throw Error(origin, 0, std::string("prepared with another ") + key + " than " + dirs[0] +
                                   " (every shard needs the same config, inputs and toi)");
  }
  if (static_cast<int>(indices.size()) != count)
    throw Error("prepare --merge: " + std::to_string(indices.size()) + " of the " + std::to_string(count) +
                " shards given (each --shard I/" + std::to_string(count) + " is needed once)");
}

}  // namespace

PrepareSummary merge_caches(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  if (shard_dirs.empty()) throw Error("prepare --merge: no shard folder given");
  if (out_dir.empty()) throw Error("prepare --merge: --out CACHE is required");
  std::vector<json> manifests;
  for (const auto& dir : shard_dirs) manifests.push_back(detail::read_manifest(dir));
  check_shard_set(manifests, shard_dirs);
  json merged = manifests[0];
  merged.erase("shard");
  merged["drives"] = json::object();
  merged["files"] = json::object();
  PrepareSummary summary;
  make_dirs(out_dir);
  for (size_t k = 0; k < manifests.size(); ++k) {
    for (const auto& [id, drive] : manifests[k].at("drives").items()) {
      if (merged["drives"].contains(id))
        throw Error(shard_dirs[k] + "/manifest.json", 0, "drive " + id + " is in two shards");
      merged["drives"][id] = drive;
      summary.frames += static_cast<int64_t>(drive.at("frames").size());
    }
    for (const auto& [rel, entry] : manifests[k].at("files").items()) {
      const std::string from = shard_dirs[k] + "/" + rel;
      const std::string bytes = read_file(from);
      if (fnv1a_hex(bytes) != entry.at("hash").get<std::string>())
        throw Error(from, 0, "content hash differs from its shard's manifest (run `toi prepare --check` on the shard)");
      atomic_write(out_dir + "/" + rel, bytes);
      merged["files"][rel] = entry;
      ++summary.computed;
    }
  }
  if (file_exists(shard_dirs[0] + "/config.yaml"))
    atomic_write(out_dir + "/config.yaml", read_file(shard_dirs[0] + "/config.yaml"));
  atomic_write(out_dir + "/manifest.json", merged.dump(1));
  return summary;
}

}  // namespace toi::prep
