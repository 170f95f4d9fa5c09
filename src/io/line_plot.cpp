// A line plot as PNG (OpenCV draws it): y against x for a few series on shared axes that start
// at zero, with labelled ticks and a legend. Used by benchmarks (hierslam_bench soak).
#include <hierslam/error.h>
#include <hierslam/visualization.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hierslam {
namespace {

// A round tick step giving about 5 to 10 ticks over [0, hi].
double tick_step(double hi) {
  double step = std::pow(10.0, std::floor(std::log10(hi)));
  while (hi / step < 5) step /= 2;
  while (hi / step > 10) step *= 2;
  return step;
}

std::string tick_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void save_line_plot(const std::string& path, const std::vector<PlotSeries>& series,
                    const std::string& title, const std::string& x_label, const std::string& y_label) {
  double x_hi = 0, y_hi = 0;
  size_t points = 0;
  for (const PlotSeries& s : series) {
    if (s.x.size() != s.y.size())
      throw Error(path + ": series '" + s.name + "' has " + std::to_string(s.x.size()) + " x and " +
                  std::to_string(s.y.size()) + " y values");
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]))
        throw Error(path + ": series '" + s.name + "' has a value that is not finite");
      x_hi = std::max(x_hi, s.x[i]), y_hi = std::max(y_hi, s.y[i]);
    }
    points += s.x.size();
  }
  if (points == 0) throw Error(path + ": no points to plot");
  x_hi = x_hi > 0 ? x_hi : 1, y_hi = y_hi > 0 ? 1.1 * y_hi : 1;  // headroom above the highest line

  const int W = 900, H = 560, left = 80, right = 30, top = 50, bottom = 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto px = [&](double x, double y) {
    return cv::Point(int(std::lround(left + x / x_hi * (W - left - right))),
                     int(std::lround(H - bottom - y / y_hi * (H - top - bottom))));
  };
  const auto text = [&](const std::string& s, cv::Point at, const cv::Scalar& c, double scale = 0.5) {
    cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, c, 1, cv::LINE_AA);
  };
  const cv::Scalar grid(230, 230, 230), ink(60, 60, 60);
  const double xs = tick_step(x_hi), ys = tick_step(y_hi);
  for (double x = 0; x <= x_hi * (1 + 1e-9); x += xs) {
    cv::line(img, px(x, 0), px(x, y_hi), grid, 1);
    text(tick_text(x), px(x, 0) + cv::Point(-12, 20), ink);
  }
  for (double y = 0; y <= y_hi * (1 + 1e-9); y += ys) {
    cv::line(img, px(0, y), px(x_hi, y), grid, 1);
    text(tick_text(y), px(0, y) + cv::Point(-70, 5), ink);
  }
  cv::rectangle(img, px(0, y_hi), px(x_hi, 0), ink, 1);
  // Distinct colours (BGR) for up to six series, then round again.
  const cv::Scalar colours[] = {{40, 40, 220}, {60, 160, 60}, {200, 120, 30},
                                {160, 60, 160}, {30, 150, 200}, {90, 90, 90}};
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& s = series[k];
    const cv::Scalar c = colours[k % 6];
    for (size_t i = 1; i < s.x.size(); ++i)
      cv::line(img, px(s.x[i - 1], s.y[i - 1]), px(s.x[i], s.y[i]), c, 2, cv::LINE_AA);
    if (s.x.size() == 1) cv::circle(img, px(s.x[0], s.y[0]), 3, c, -1, cv::LINE_AA);
    text(s.name, {left + 12, top + 22 + int(k) * 20}, c);
  }
  if (!title.empty()) text(title, {left, 22}, cv::Scalar(0, 0, 0), 0.6);
  text(x_label, {W / 2 - 40, H - 15}, ink);
  text(y_label, {8, top - 6}, ink);
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot write PNG (" + e.what() + ")");
  }
  if (!ok) throw Error(path + ": cannot write PNG (does the folder exist and is it writable?)");
}

}  // namespace hierslam
