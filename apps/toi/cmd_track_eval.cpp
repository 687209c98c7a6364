// `toi track-eval`: the MOTChallenge tracking metrics (CLEAR MOT and the identity measures) of
// tracker outputs against their ground truth, one row per sequence and OVERALL, as the 2D MOT
// 2015 devkit computes them (eval/mot_metrics.h).
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common.h"
#include "core/text.h"
#include "data/parsers.h"
#include "eval/mot_metrics.h"

namespace toi::app {
namespace {

struct TrackEvalArgs {
  std::vector<std::string> gt_files;
  std::vector<std::string> track_files;
  std::vector<std::string> names;
  std::string gt_format = "mot";
  bool json = false;
};

// The MOT layout's SEQ/gt/gt.txt gives SEQ; any other file its stem.
std::string sequence_name(const std::string& gt_file) {
  const std::filesystem::path path = std::filesystem::path(gt_file).lexically_normal();
  const std::filesystem::path folder = path.parent_path();
  if (path.filename() == "gt.txt" && folder.filename() == "gt" && folder.has_parent_path() &&
      !folder.parent_path().filename().empty())
    return folder.parent_path().filename().string();
  return path.stem().string();
}

template <class Row, class Id>
void add_boxes(const std::vector<Row>& rows, Id id, std::vector<eval::MotBox>& boxes) {
  for (const auto& r : rows)
    boxes.push_back(eval::MotBox{r.frame, id(r), r.box.x1, r.box.y1, r.box.width(), r.box.height()});
}

// A file's boxes with 0-based frames: MOTChallenge (flag / conf 0 rows dropped by parse_mot),
// or, for a ground truth, a TOI annotation or KITTI tracking labels (DontCare dropped).
std::vector<eval::MotBox> read_mot_boxes(const std::string& path, const std::string& format = "mot") {
  std::vector<eval::MotBox> boxes;
  const std::string text = read_file(path);
  if (format == "toi")
    add_boxes(data::parse_toi(text, path), [](const auto& r) { return r.obj_id; }, boxes);
  else if (format == "kitti-tracking")
    add_boxes(data::parse_kitti_tracking(text, path), [](const auto& r) { return r.track_id; }, boxes);
  else
    add_boxes(data::parse_mot(text, path), [](const auto& r) { return r.track_id; }, boxes);
  return boxes;
}

void check_args(const TrackEvalArgs& args) {
  if (args.gt_files.size() != args.track_files.size())
    throw CLI::ValidationError("track-eval",
                               "expected as many --tracks as --gt files (pairs in order), got " +
                                   std::to_string(args.gt_files.size()) + " --gt and " +
                                   std::to_string(args.track_files.size()) + " --tracks");
  if (!args.names.empty() && args.names.size() != args.gt_files.size())
    throw CLI::ValidationError("track-eval", "expected one --names entry per --gt file, got " +
                                                 std::to_string(args.names.size()) + " for " +
                                                 std::to_string(args.gt_files.size()));
}

eval::MotMetrics evaluate_pair(const std::string& name, const std::string& gt_file,
                               const std::string& gt_format, const std::string& track_file) {
  eval::MotOptions options;
  options.gt_origin = gt_file;
  options.tracks_origin = track_file;
  return eval::evaluate_mot_sequence(name, read_mot_boxes(gt_file, gt_format), read_mot_boxes(track_file),
                                     options);
}

nlohmann::ordered_json metrics_json(const eval::MotMetrics& m) {
  const eval::MotCounts& c = m.counts;
  nlohmann::ordered_json j;
  j["name"] = m.name;
  j["IDF1"] = m.idf1;
  j["IDP"] = m.idp;
  j["IDR"] = m.idr;
  j["Rcll"] = m.recall;
  j["Prcn"] = m.precision;
  j["FAR"] = m.far;
  j["GT"] = c.coverage.gt_trajectories;
  j["MT"] = c.coverage.mostly_tracked;
  j["PT"] = c.coverage.partially_tracked;
  j["ML"] = c.coverage.mostly_lost;
  j["FP"] = c.events.false_positives;
  j["FN"] = c.events.misses;
  j["IDs"] = c.events.id_switches;
  j["FM"] = c.fragmentations;
  j["MOTA"] = m.mota;
  j["MOTP"] = m.motp;
  j["frames"] = c.events.frames;
  j["gt_boxes"] = c.events.gt_boxes;
  j["track_boxes"] = c.events.track_boxes;
  j["matches"] = c.events.matches;
  j["IDTP"] = c.identity.idtp;
  j["IDFP"] = c.identity.idfp;
  j["IDFN"] = c.identity.idfn;
  return j;
}

void run_track_eval(const TrackEvalArgs& args) {
  check_args(args);
  std::vector<eval::MotMetrics> sequences;
  for (size_t i = 0; i < args.gt_files.size(); ++i) {
    const std::string name = args.names.empty() ? sequence_name(args.gt_files[i]) : args.names[i];
    sequences.push_back(evaluate_pair(name, args.gt_files[i], args.gt_format, args.track_files[i]));
  }
  if (!args.json) {
    std::cout << eval::mot_table(sequences);
    return;
  }
  nlohmann::ordered_json out;
  out["min_iou"] = eval::MotOptions{}.min_iou;
  out["sequences"] = nlohmann::ordered_json::array();
  for (const auto& s : sequences) out["sequences"].push_back(metrics_json(s));
  out["overall"] = metrics_json(eval::overall_mot_metrics(sequences));
  std::cout << out.dump(2) << "\n";
}

}  // namespace

void add_track_eval_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "track-eval",
      "Score tracker outputs against ground truth with the MOTChallenge metrics (CLEAR MOT,\n"
      "IDF1) as the 2D MOT 2015 devkit computes them: one row per sequence, then OVERALL");
  cmd->footer(
      "OVERALL sums the counts over the sequences and recomputes the ratios from the sums.\n"
      "Files are MOTChallenge text (frame,id,left,top,width,height,conf,...; frames from 1);\n"
      "the ground truth may also be a TOI annotation or KITTI tracking labels (--gt-format).\n"
      "A box matches an object when IoU >= 0.5; ground-truth rows with flag (column 7) 0 are\n"
      "not scored, nor are tracker rows after the last ground-truth frame. Each frame keeps\n"
      "last frame's matches that still overlap, then assigns the rest optimally (most\n"
      "matches, then the highest total IoU).\n\n"
      "Columns (percent unless a count):\n"
      "  IDF1  identity F1: 2 IDTP / (ground-truth boxes + tracker boxes), after the one best\n"
      "        matching of whole ground-truth trajectories to whole tracks; IDP, IDR its\n"
      "        precision IDTP / (IDTP + IDFP) and recall IDTP / (IDTP + IDFN)\n"
      "  Rcll  matched ground-truth boxes / ground-truth boxes\n"
      "  Prcn  matched tracker boxes / tracker boxes\n"
      "  GT    ground-truth trajectories: MT mostly tracked (matched in > 80 % of their\n"
      "        frames), PT partially tracked, ML mostly lost (< 20 %)\n"
      "  FP    tracker boxes matching no object;  FN  ground-truth boxes missed\n"
      "  IDs   ID switches: an object matched to another track than at its last match\n"
      "        (counted when the object is annotated in the previous frame, as the devkit)\n"
      "  FM    fragmentations: an object's track interrupted (tracked, then untracked or not\n"
      "        annotated, then tracked again)\n"
      "  MOTA  1 - (FN + FP + IDs) / ground-truth boxes (can be negative)\n"
      "  MOTP  mean IoU of the matched boxes");
  auto args = std::make_shared<TrackEvalArgs>();
  cmd->add_option("--gt", args->gt_files, "ground-truth files (gt/gt.txt), one per sequence")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--tracks", args->track_files,
                  "tracker outputs, one per --gt file, in the same order")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--gt-format", args->gt_format,
                  "format of --gt: mot (gt.txt), toi (an annotation file, frames from 0) or kitti-tracking (label_02)")
      ->check(CLI::IsMember({"mot", "toi", "kitti-tracking"}))
      ->capture_default_str();
  cmd->add_option("--names", args->names,
                  "sequence names, one per --gt file (default: the folder holding gt/gt.txt, else "
                  "the file name without extension)");
  cmd->add_flag("--json", args->json,
                "print JSON instead of the table: every metric and count per sequence and overall");
  cmd->callback([args] { run_track_eval(*args); });
}

}  // namespace toi::app
