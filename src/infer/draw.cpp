#include "infer/draw.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include "core/error.h"
#include "core/fs.h"

namespace toi::infer {

namespace {

cv::Rect to_rect(const data::Box& b, const cv::Size& size) {
  const int x1 = std::clamp(static_cast<int>(std::floor(b.x1)), 0, size.width - 1);
  const int y1 = std::clamp(static_cast<int>(std::floor(b.y1)), 0, size.height - 1);
  const int x2 = std::clamp(static_cast<int>(std::ceil(b.x2)), x1 + 1, size.width);
  const int y2 = std::clamp(static_cast<int>(std::ceil(b.y2)), y1 + 1, size.height);
  return {x1, y1, x2 - x1, y2 - y1};
}

// Text with a dark outline, readable on any background.
void put_label(cv::Mat& img, const std::string& text, cv::Point at, const cv::Scalar& colour, double scale) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

// An arrow at the top centre pointing the way the driver intends to go.
void draw_intention(cv::Mat& img, int intention, double yaw_rate) {
  const int cx = img.cols / 2, cy = std::max(24, img.rows / 12), len = std::max(18, img.rows / 14);
  cv::Point from{cx, cy + len / 2}, to{cx, cy - len / 2};
  if (intention > 0) from = {cx + len / 2, cy}, to = {cx - len / 2, cy};
  if (intention < 0) from = {cx - len / 2, cy}, to = {cx + len / 2, cy};
  cv::arrowedLine(img, from, to, {0, 0, 0}, 5, cv::LINE_AA, 0, 0.4);
  cv::arrowedLine(img, from, to, {255, 255, 255}, 2, cv::LINE_AA, 0, 0.4);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s  E=%+.2f deg/s", intention_name(intention).c_str(), yaw_rate);
  put_label(img, buf, {cx + len, cy + 5}, {255, 255, 255}, 0.5);
}

// A filled triangle in the box's top-left corner, coloured by the ground truth.
void draw_truth_tag(cv::Mat& img, const cv::Rect& r, int label) {
  const int side = std::clamp(std::min(r.width, r.height) / 3, 6, 16);
  const std::vector<cv::Point> tag{{r.x, r.y}, {r.x + side, r.y}, {r.x, r.y + side}};
  cv::fillConvexPoly(img, tag, label == 1 ? kImportantColour : kUnimportantColour, cv::LINE_AA);
}

// `text` after a colour swatch at x; returns the x after it.
int legend_item(cv::Mat& img, int x, int y, const cv::Scalar& colour, const std::string& text) {
  cv::rectangle(img, cv::Rect(x, y - 9, 10, 10), colour, cv::FILLED);
  put_label(img, text, {x + 14, y}, {255, 255, 255}, 0.42);
  int baseline = 0;
  return x + 14 + cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.42, 1, &baseline).width + 12;
}

// The short tag of a reason beside the score ("" for none): the label stays one line.
const char* reason_tag(const std::string& reason) {
  static const std::map<std::string, const char*> tags = {
      {"distance", "near"},   {"path", "path"},          {"closing", "closing"}, {"lateral", "lateral"},
      {"turn", "turn"},       {"age", "tracked"},        {"scene", "crowd"},     {"intention", "intent"},
      {"semantic", "context"}, {"traffic_rule", "rule"}, {"bottom_up", "motion"}};
  const auto it = tags.find(reason);
  return it == tags.end() ? reason.c_str() : it->second;
}

// Under the frame number: what the box colours and corner tags mean.
void draw_legend(cv::Mat& img, bool with_truth) {
  int x = 8 + legend_item(img, 8, 40, kImportantColour, "predicted important") - 8;
  legend_item(img, x, 40, kUnimportantColour, "predicted not (box colour)");
  if (!with_truth) return;
  x = legend_item(img, 8, 58, kImportantColour, "truth important");
  x = legend_item(img, x, 58, kUnimportantColour, "truth not (corner tag)");
  put_label(img, "FN missed, FP false alarm", {x, 58}, {255, 255, 255}, 0.42);
}

}  // namespace

cv::Mat draw_frame(const cv::Mat& bgr, const FrameResult& result, const std::vector<data::Lane>& lanes,
                   const InferConfig& config) {
  cv::Mat img = bgr.clone();
  if (config.draw_gate) {
    cv::Mat overlay = img.clone();
    bool any = false;
    for (const auto& o : result.objects) {
      if (o.gate_pc < 0) continue;
      cv::rectangle(overlay, to_rect(o.box, img.size()), o.gate_pc < 1 ? kPenalisedColour : kKeptColour,
                    cv::FILLED);
      any = true;
    }
    if (any) cv::addWeighted(overlay, 0.4, img, 0.6, 0, img);
  }
  if (config.draw_lanes)
    for (const auto& lane : lanes) {
      std::vector<cv::Point> pts;
      for (const auto& [x, y] : lane.points) pts.emplace_back(cvRound(x), cvRound(y));
      if (pts.size() >= 2) cv::polylines(img, pts, false, kLaneColour, 2, cv::LINE_AA);
    }
  bool with_truth = false;
  for (const auto& o : result.objects) {
    const cv::Scalar colour = o.important ? kImportantColour : kUnimportantColour;
    const cv::Rect r = to_rect(o.box, img.size());
    cv::rectangle(img, r, colour, 2, cv::LINE_AA);
    const bool known = o.label == 0 || o.label == 1;
    if (known) draw_truth_tag(img, r, o.label);
    with_truth |= known;
    const char* miss = !known || o.label == static_cast<int>(o.important) ? "" : o.label == 1 ? " FN" : " FP";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%d: %.2f%s%s%s", o.track_id, o.score, o.reason.empty() ? "" : " ",
                  reason_tag(o.reason), miss);
    put_label(img, buf, {r.x, std::max(12, r.y - 4)}, colour, 0.45);
  }
  draw_intention(img, result.intention, result.yaw_rate_deg_s);
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame %d", result.frame);
  put_label(img, buf, {8, 20}, {255, 255, 255}, 0.5);
  draw_legend(img, with_truth);
  return img;
}

VideoSink::VideoSink(std::string path, double fps) : path_(std::move(path)), fps_(fps) {
  if (fps_ <= 0) throw Error(path_, 0, "video frame rate must be > 0");
  // The temporary keeps the extension, so that OpenCV picks the MP4 container.
  tmp_path_ = path_ + ".tmp.mp4";
  const auto parent = std::filesystem::path(path_).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
}

VideoSink::~VideoSink() {
  if (writer_.isOpened()) {
    writer_.release();
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);  // never leave a half-written video that looks whole
  }
}

void VideoSink::write(const cv::Mat& bgr) {
  if (!writer_.isOpened()) {
    if (frames_ > 0) throw Error(path_, 0, "video already closed");
    size_ = bgr.size();
    if (!writer_.open(tmp_path_, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps_, size_, true))
      throw Error(path_, 0, "OpenCV cannot open an MP4 (mp4v) writer (no FFmpeg video backend?)");
  }
  if (bgr.size() == size_) {
    writer_.write(bgr);
  } else {
    cv::Mat resized;
    cv::resize(bgr, resized, size_);
    writer_.write(resized);
  }
  ++frames_;
}

void VideoSink::close() {
  if (!writer_.isOpened()) {
    if (frames_ == 0) throw Error(path_, 0, "no frame was written: an empty video is not written");
    return;
  }
  writer_.release();
  // OpenCV reports no write error (e.g. a full disk): read the temporary back before it may
  // take the final name, so that a truncated video never looks whole.
  int read_back = -1;
  try {
    read_back = count_video_frames(tmp_path_);
  } catch (const Error&) {
  }
  std::error_code ec;
  if (read_back != frames_) {
    std::filesystem::remove(tmp_path_, ec);
    throw Error(path_, 0, "the video is incomplete: " + std::to_string(std::max(read_back, 0)) + " of " +
                              std::to_string(frames_) + " frames read back (is the disk full?); nothing was written");
  }
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) throw Error(path_, 0, "cannot rename " + tmp_path_ + " into place: " + ec.message());
}

int count_video_frames(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path, 0, "no such video file");
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) throw Error(path, 0, "OpenCV cannot open this video");
  int n = 0;
  cv::Mat frame;
  while (cap.read(frame)) ++n;
  return n;
}

}  // namespace toi::infer
