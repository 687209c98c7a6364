#include "train/pr_plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/fs.h"

namespace toi::train {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kWhite(255, 255, 255);
// BGR colours of successive series.
const cv::Scalar kColours[] = {{180, 90, 20}, {30, 120, 230}, {60, 160, 40}, {40, 40, 200}};
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

void text_centred(cv::Mat& img, const std::string& s, cv::Point at, double scale, int thick = 1) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, thick, &baseline);
  cv::putText(img, s, {at.x - size.width / 2, at.y + size.height / 2}, kFont, scale, kBlack,
              thick, cv::LINE_AA);
}

}  // namespace

void write_pr_curve_png(const std::string& path, const std::vector<PrCurveSeries>& series,
                        const std::string& title, int width, int height) {
  cv::Mat img(height, width, CV_8UC3, kWhite);
  const int left = 90, right = 30, top = 60, bottom = 80;
  const int pw = width - left - right, ph = height - top - bottom;
  auto to_px = [&](double recall, double precision) {
    return cv::Point(left + static_cast<int>(recall * pw + 0.5),
                     top + static_cast<int>((1.0 - precision) * ph + 0.5));
  };

  // Grid, ticks and tick labels every 0.1.
  for (int i = 0; i <= 10; ++i) {
    const double v = i / 10.0;
    const cv::Point xb = to_px(v, 0), xt = to_px(v, 1), yl = to_px(0, v), yr = to_px(1, v);
    cv::line(img, xb, xt, kGrid, 1);
    cv::line(img, yl, yr, kGrid, 1);
    cv::line(img, xb, xb + cv::Point(0, 6), kBlack, 1);
    cv::line(img, yl, yl - cv::Point(6, 0), kBlack, 1);
    char label[8];
    std::snprintf(label, sizeof label, "%.1f", v);
    text_centred(img, label, xb + cv::Point(0, 20), 0.45);
    text_centred(img, label, yl - cv::Point(28, 0), 0.45);
  }
  cv::rectangle(img, to_px(0, 1), to_px(1, 0), kBlack, 1);
  text_centred(img, "Recall", {left + pw / 2, height - 30}, 0.65);
  // Vertical y-axis label: draw horizontally on a small canvas and rotate it.
  {
    int baseline = 0;
    const cv::Size size = cv::getTextSize("Precision", kFont, 0.65, 1, &baseline);
    cv::Mat label(size.height + baseline + 6, size.width + 6, CV_8UC3, kWhite);
    cv::putText(label, "Precision", {3, size.height + 2}, kFont, 0.65, kBlack, 1, cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int x = 14, y = top + ph / 2 - rotated.rows / 2;
    if (y >= 0 && y + rotated.rows <= height) rotated.copyTo(img(cv::Rect(x, y, rotated.cols, rotated.rows)));
  }
  text_centred(img, title, {width / 2, 28}, 0.7, 2);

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
  const int row = 24;
  const int lx = left + 16, ly = top + ph - 16 - row * static_cast<int>(series.size());
  for (size_t s = 0; s < series.size(); ++s) {
    const cv::Scalar colour = kColours[s % (sizeof kColours / sizeof kColours[0])];
    const int y = ly + row * static_cast<int>(s) + row / 2;
    char ap[32];
    if (std::isnan(series[s].ap))
      std::snprintf(ap, sizeof ap, "AP n/a");
    else
      std::snprintf(ap, sizeof ap, "AP = %.3f", series[s].ap);
    const std::string text = series[s].label + " (" + ap + ")";
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, kFont, 0.55, 1, &baseline);
    cv::rectangle(img, {lx - 6, y - row / 2}, {lx + 40 + size.width + 6, y + row / 2}, kWhite,
                  cv::FILLED);
    cv::line(img, {lx, y}, {lx + 30, y}, colour, 3, cv::LINE_AA);
    cv::putText(img, text, {lx + 38, y + size.height / 2}, kFont, 0.55, kBlack, 1, cv::LINE_AA);
  }

  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw Error(path, 0, "cannot encode the PR curve as PNG");
  atomic_write(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace toi::train
