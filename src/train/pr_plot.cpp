#include "train/pr_plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/fs.h"

namespace toi::train {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kWhite(255, 255, 255), kDiagonal(150, 150, 150);
// BGR colours of successive series.
const cv::Scalar kColours[] = {{180, 90, 20}, {30, 120, 230}, {60, 160, 40}, {40, 40, 200}};
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

void text_centred(cv::Mat& img, const std::string& s, cv::Point at, double scale, int thick = 1) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, thick, &baseline);
  cv::putText(img, s, {at.x - size.width / 2, at.y + size.height / 2}, kFont, scale, kBlack,
              thick, cv::LINE_AA);
}

// A plot area over [0, 1] x [0, 1] on a white canvas: grid, ticks and labels every 0.1, the
// axis names and the title; `bottom` pixels below it for the x labels and whatever follows.
struct Plot {
  cv::Mat img;
  int left = 90, top = 60, pw = 0, ph = 0;
  cv::Point to_px(double x, double y) const {
    return {left + static_cast<int>(x * pw + 0.5), top + static_cast<int>((1.0 - y) * ph + 0.5)};
  }
};

Plot unit_axes(int width, int height, int bottom, const std::string& x_name, const std::string& y_name,
               const std::string& title) {
  Plot p;
  p.img = cv::Mat(height, width, CV_8UC3, kWhite);
  const int right = 30;
  p.pw = width - p.left - right, p.ph = height - p.top - bottom;
  cv::Mat& img = p.img;
  for (int i = 0; i <= 10; ++i) {
    const double v = i / 10.0;
    const cv::Point xb = p.to_px(v, 0), xt = p.to_px(v, 1), yl = p.to_px(0, v), yr = p.to_px(1, v);
    cv::line(img, xb, xt, kGrid, 1);
    cv::line(img, yl, yr, kGrid, 1);
    cv::line(img, xb, xb + cv::Point(0, 6), kBlack, 1);
    cv::line(img, yl, yl - cv::Point(6, 0), kBlack, 1);
    char label[8];
    std::snprintf(label, sizeof label, "%.1f", v);
    text_centred(img, label, xb + cv::Point(0, 20), 0.45);
    text_centred(img, label, yl - cv::Point(28, 0), 0.45);
  }
  cv::rectangle(img, p.to_px(0, 1), p.to_px(1, 0), kBlack, 1);
  text_centred(img, x_name, {p.left + p.pw / 2, p.top + p.ph + 50}, 0.65);
  // Vertical y-axis label: draw horizontally on a small canvas and rotate it.
  {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(y_name, kFont, 0.65, 1, &baseline);
    cv::Mat label(size.height + baseline + 6, size.width + 6, CV_8UC3, kWhite);
    cv::putText(label, y_name, {3, size.height + 2}, kFont, 0.65, kBlack, 1, cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int x = 14, y = p.top + p.ph / 2 - rotated.rows / 2;
    if (y >= 0 && y + rotated.rows <= height) rotated.copyTo(img(cv::Rect(x, y, rotated.cols, rotated.rows)));
  }
  text_centred(img, title, {width / 2, 28}, 0.7, 2);
  return p;
}

const cv::Scalar& colour_of(size_t s) { return kColours[s % (sizeof kColours / sizeof kColours[0])]; }

// One legend line per text, each with its series' colour, from (x, y) down.
void draw_legend(cv::Mat& img, const std::vector<std::string>& texts, int x, int y) {
  const int row = 24;
  for (size_t s = 0; s < texts.size(); ++s) {
    const int cy = y + row * static_cast<int>(s) + row / 2;
    int baseline = 0;
    const cv::Size size = cv::getTextSize(texts[s], kFont, 0.55, 1, &baseline);
    cv::rectangle(img, {x - 6, cy - row / 2}, {x + 40 + size.width + 6, cy + row / 2}, kWhite, cv::FILLED);
    cv::line(img, {x, cy}, {x + 30, cy}, colour_of(s), 3, cv::LINE_AA);
    cv::putText(img, texts[s], {x + 38, cy + size.height / 2}, kFont, 0.55, kBlack, 1, cv::LINE_AA);
  }
}

void write_png(const std::string& path, const cv::Mat& img, const char* what) {
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw Error(path, 0, std::string("cannot encode the ") + what + " as PNG");
  atomic_write(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace

void write_pr_curve_png(const std::string& path, const std::vector<PrCurveSeries>& series,
                        const std::string& title, int width, int height) {
  Plot plot = unit_axes(width, height, 80, "Recall", "Precision", title);
  cv::Mat& img = plot.img;
  auto to_px = [&](double recall, double precision) { return plot.to_px(recall, precision); };

  // Each curve as the step function whose area is the AP: precision P_k on (R_{k-1}, R_k].
  for (size_t s = 0; s < series.size(); ++s) {
    const auto& c = series[s].curve;
    const cv::Scalar colour = kColours[s % (sizeof kColours / sizeof kColours[0])];
    for (size_t k = 1; k < c.size(); ++k) {
      const cv::Point a = to_px(c[k - 1].recall, c[k].precision);
      const cv::Point b = to_px(c[k].recall, c[k].precision);
      cv::line(img, a, b, colour, 2, cv::LINE_AA);
      if (k + 1 < c.size()) cv::line(img, b, to_px(c[k].recall, c[k + 1].precision), colour, 2, cv::LINE_AA);
    }
  }

  // Legend, bottom left inside the plot.
  std::vector<std::string> texts;
  for (const auto& sr : series) {
    char ap[32];
    if (std::isnan(sr.ap))
      std::snprintf(ap, sizeof ap, "AP n/a");
    else
      std::snprintf(ap, sizeof ap, "AP = %.3f", sr.ap);
    texts.push_back(sr.label + " (" + ap + ")");
  }
  draw_legend(img, texts, plot.left + 16, plot.top + plot.ph - 16 - 24 * static_cast<int>(series.size()));
  write_png(path, img, "PR curve");
}

void write_reliability_png(const std::string& path, const std::vector<ReliabilitySeries>& series,
                           const std::string& title, int width, int height) {
  const int count_rows = 24 * static_cast<int>(series.size());
  Plot plot = unit_axes(width, height, 90 + count_rows, "Score (mean of each bin)", "Fraction important", title);
  cv::Mat& img = plot.img;
  // The diagonal (perfect calibration), dashed.
  for (int i = 0; i < 40; i += 2)
    cv::line(img, plot.to_px(i / 40.0, i / 40.0), plot.to_px((i + 1) / 40.0, (i + 1) / 40.0), kDiagonal, 1,
             cv::LINE_AA);
  for (size_t s = 0; s < series.size(); ++s) {
    std::vector<cv::Point> points;  // the non-empty bins: (mean score, fraction important)
    for (const auto& b : series[s].bins)
      if (b.count > 0) points.push_back(plot.to_px(b.mean_score, b.fraction_important));
    if (points.empty()) continue;
    cv::polylines(img, points, false, colour_of(s), 2, cv::LINE_AA);
    for (const auto& p : points) cv::circle(img, p, 4, colour_of(s), cv::FILLED, cv::LINE_AA);
  }
  // Objects per bin, one row per series in its colour, under each bin's centre.
  for (size_t s = 0; s < series.size(); ++s) {
    const auto& bins = series[s].bins;
    const int y = plot.top + plot.ph + 78 + 24 * static_cast<int>(s);
    cv::putText(img, "objects", {8, y + 5}, kFont, 0.42, colour_of(s), 1, cv::LINE_AA);
    for (size_t b = 0; b < bins.size(); ++b) {
      const double centre = (static_cast<double>(b) + 0.5) / static_cast<double>(bins.size());
      int baseline = 0;
      const std::string n = std::to_string(bins[b].count);
      const cv::Size size = cv::getTextSize(n, kFont, 0.38, 1, &baseline);
      cv::putText(img, n, {plot.to_px(centre, 0).x - size.width / 2, y + 5}, kFont, 0.38, colour_of(s), 1,
                  cv::LINE_AA);
    }
  }
  std::vector<std::string> texts;
  for (const auto& sr : series) {
    char ece[32];
    std::snprintf(ece, sizeof ece, "ECE = %.3f", sr.ece);
    texts.push_back(sr.label + " (" + ece + ")");
  }
  draw_legend(img, texts, plot.left + 16, plot.top + 16);
  write_png(path, img, "reliability diagram");
}

}  // namespace toi::train
