// PNG line plots of evaluation results, drawn with OpenCV (no plotting library needed).
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"

namespace hulltrack {
namespace {

struct Series {
  std::string label;
  std::vector<double> x, y;  // NaN y breaks the line
  cv::Scalar colour;
  int thickness = 1;
  bool dashed = false;
};

// 1, 2 or 5 times a power of ten, about range / 6.
double niceStep(double range) {
  if (!(range > 0)) return 1;
  const double raw = range / 6;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * power) return m * power;
  return 10 * power;
}

std::string tickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  return fmt::format("{:.{}f}", std::abs(v) < step * 1e-6 ? 0.0 : v, decimals);
}

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kAxis(60, 60, 60);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Mat linePlot(const std::vector<Series>& series, const std::string& title,
                 const std::string& x_label, const std::string& y_label, bool y_from_zero) {
  const cv::Size size(1100, 620);
  const int left = 90, right = 230, top = 50, bottom = 70;
  cv::Mat img(size, CV_8UC3, cv::Scalar(255, 255, 255));
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const Series& s : series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]), y1 = std::max(y1, s.y[i]);
    }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (y_from_zero) y0 = std::min(0.0, y0);
  if (x1 - x0 < 1e-9) x1 = x0 + 1;
  if (y1 - y0 < 1e-9)
    y1 = y0 + std::max(1e-3, std::abs(y0) * 0.1), y0 -= y_from_zero ? 0 : (y1 - y0);
  const double y_pad = 0.05 * (y1 - y0);
  y1 += y_pad;
  if (!y_from_zero) y0 -= y_pad;
  const cv::Rect area(left, top, size.width - left - right, size.height - top - bottom);
  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(area.x + (x - x0) / (x1 - x0) * area.width)),
                     static_cast<int>(std::lround(area.y + (y1 - y) / (y1 - y0) * area.height)));
  };
  // Grid and ticks.
  const double xs = niceStep(x1 - x0), ys = niceStep(y1 - y0);
  for (double x = std::ceil(x0 / xs) * xs; x <= x1 + 1e-9; x += xs) {
    const cv::Point p = px(x, y0);
    cv::line(img, {p.x, area.y}, {p.x, area.y + area.height}, kGrid, 1);
    const std::string text = tickLabel(x, xs);
    int base;
    const cv::Size ts = cv::getTextSize(text, kFont, 0.45, 1, &base);
    cv::putText(img, text, {p.x - ts.width / 2, area.y + area.height + 20}, kFont, 0.45, kAxis, 1,
                cv::LINE_AA);
  }
  for (double y = std::ceil(y0 / ys) * ys; y <= y1 + 1e-9; y += ys) {
    const cv::Point p = px(x0, y);
    cv::line(img, {area.x, p.y}, {area.x + area.width, p.y}, kGrid, 1);
    const std::string text = tickLabel(y, ys);
    int base;
    const cv::Size ts = cv::getTextSize(text, kFont, 0.45, 1, &base);
    cv::putText(img, text, {area.x - ts.width - 8, p.y + ts.height / 2}, kFont, 0.45, kAxis, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, area, kAxis, 1);
  // Curves, clipped to the plot area.
  cv::Mat inner = img(area);
  for (const Series& s : series) {
    bool have = false;
    cv::Point2d last;
    double travelled = 0;  // along the curve, pixels: dashes of 8 px with gaps of 5 px
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.y[i])) {
        have = false;
        continue;
      }
      const cv::Point2d p = cv::Point2d(px(s.x[i], s.y[i]) - area.tl());
      if (have && !s.dashed) {
        cv::line(inner, last, p, s.colour, s.thickness, cv::LINE_AA);
      } else if (have) {
        const double length = cv::norm(p - last);
        for (double a = 0; a < length;) {
          const double phase = std::fmod(travelled + a, 13.0);
          const double piece = std::min(length - a, phase < 8 ? 8 - phase : 13 - phase);
          if (phase < 8)
            cv::line(inner, last + (p - last) * (a / length),
                     last + (p - last) * ((a + piece) / length), s.colour, s.thickness,
                     cv::LINE_AA);
          a += std::max(piece, 1e-3);
        }
        travelled += length;
      }
      last = p;
      have = true;
    }
  }
  // Title, axis labels (the y label rotated), legend.
  int base;
  cv::Size ts = cv::getTextSize(title, kFont, 0.7, 2, &base);
  cv::putText(img, title, {area.x + (area.width - ts.width) / 2, 32}, kFont, 0.7, kBlack, 2,
              cv::LINE_AA);
  ts = cv::getTextSize(x_label, kFont, 0.55, 1, &base);
  cv::putText(img, x_label, {area.x + (area.width - ts.width) / 2, size.height - 22}, kFont, 0.55,
              kBlack, 1, cv::LINE_AA);
  ts = cv::getTextSize(y_label, kFont, 0.55, 1, &base);
  cv::Mat label(ts.height + base + 4, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(label, y_label, {2, ts.height + 1}, kFont, 0.55, kBlack, 1, cv::LINE_AA);
  cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int ly = std::max(0, area.y + (area.height - label.rows) / 2);
  if (ly + label.rows <= img.rows) label.copyTo(img(cv::Rect(14, ly, label.cols, label.rows)));
  int row = area.y + 10;
  for (const Series& s : series) {
    const int lx = area.x + area.width + 15;
    if (s.dashed) {
      for (int k = 0; k < 3; ++k)
        cv::line(img, {lx + k * 12, row}, {lx + k * 12 + 7, row}, s.colour, s.thickness,
                 cv::LINE_AA);
    } else {
      cv::line(img, {lx, row}, {lx + 32, row}, s.colour, s.thickness, cv::LINE_AA);
    }
    cv::putText(img, s.label, {lx + 42, row + 5}, kFont, 0.48, kBlack, 1, cv::LINE_AA);
    row += 24;
  }
  return img;
}

// Twelve distinguishable colours (BGR), one per Table-1 joint.
const std::array<cv::Scalar, kTableOneJointCount> kJointColours = {
    cv::Scalar(180, 119, 31),  cv::Scalar(232, 199, 174), cv::Scalar(14, 127, 255),
    cv::Scalar(120, 187, 255), cv::Scalar(44, 160, 44),   cv::Scalar(138, 223, 152),
    cv::Scalar(40, 39, 214),   cv::Scalar(150, 152, 255), cv::Scalar(189, 103, 148),
    cv::Scalar(213, 176, 197), cv::Scalar(75, 86, 140),   cv::Scalar(148, 156, 196)};

void save(const cv::Mat& img, const std::filesystem::path& file) {
  if (!cv::imwrite(file.string(), img)) throw Error(file.string() + ": cannot be written");
}

}  // namespace

std::vector<std::filesystem::path> writeEvaluationPlots(const Evaluation& e,
                                                        const JointTrack& result,
                                                        const JointTrack& truth, Joint joint,
                                                        int axis,
                                                        const std::filesystem::path& dir) {
  if (axis < 0 || axis > 2) throw Error("eval plot: axis must be 0 (x), 1 (y) or 2 (z)");
  std::filesystem::create_directories(dir);
  std::vector<std::filesystem::path> written;

  std::vector<Series> per_joint;
  for (int j = 0; j < kTableOneJointCount; ++j) {
    Series s{std::string(kJointLabels[j]), e.frame_time, {}, kJointColours[j], 1, false};
    for (const auto& f : e.frame_joint_m) s.y.push_back(f[j] * 100);
    per_joint.push_back(std::move(s));
  }
  Series mean{"Mean", e.frame_time, {}, kBlack, 2, false};
  for (double m : e.frame_mean_m) mean.y.push_back(m * 100);
  per_joint.push_back(mean);
  save(linePlot(per_joint, "Joint position error per joint", "time (s)", "error (cm)", true),
       dir / "error_per_joint.png");
  written.push_back(dir / "error_per_joint.png");

  Series threshold{fmt::format("lost > {:.0f} cm", e.lost_threshold_m * 100),
                   {e.frame_time.front(), e.frame_time.back()},
                   {e.lost_threshold_m * 100, e.lost_threshold_m * 100},
                   cv::Scalar(40, 39, 214),
                   1,
                   true};
  save(linePlot({mean, threshold},
                fmt::format("Average joint position error (mean {:.2f} cm)", e.mean_m * 100),
                "time (s)", "error averaged over joints (cm)", true),
       dir / "error_mean.png");
  written.push_back(dir / "error_mean.png");

  const int j = static_cast<int>(joint);
  const char axis_name = "xyz"[axis];
  Series truth_series{"ground truth", {}, {}, kBlack, 2, false};
  Series result_series{"tracked", {}, {}, cv::Scalar(180, 119, 31), 2, true};
  for (const JointFrame& f : truth.frames) {
    truth_series.x.push_back(f.time);
    truth_series.y.push_back(f.joints[j] ? (*f.joints[j])[axis] : NAN);
  }
  for (const JointFrame& f : result.frames) {
    result_series.x.push_back(f.time);
    result_series.y.push_back(f.joints[j] ? (*f.joints[j])[axis] : NAN);
  }
  const std::string name = fmt::format("coordinate_{}_{}.png", kJointNames[j], axis_name);
  save(linePlot({truth_series, result_series},
                fmt::format("{} {}-coordinate: tracked against ground truth", kJointLabels[j],
                            axis_name),
                "time (s)", fmt::format("{} (m, world)", axis_name), false),
       dir / name);
  written.push_back(dir / name);
  return written;
}

void writeErrorDistributionPlot(
    const std::vector<std::pair<std::string, std::vector<double>>>& samples_m,
    const std::string& title, double lost_threshold_m, const std::filesystem::path& file) {
  const cv::Scalar colours[] = {cv::Scalar(180, 119, 31), cv::Scalar(14, 127, 255),
                                cv::Scalar(44, 160, 44), cv::Scalar(189, 103, 148)};
  std::vector<Series> series;
  double largest = lost_threshold_m;
  for (const auto& [label, values] : samples_m) {
    if (values.empty()) continue;
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    largest = std::max(largest, sorted.back());
    Series s{fmt::format("{} ({})", label, sorted.size()), {}, {},
             colours[series.size() % std::size(colours)],  2,  false};
    // A step curve: the share jumps at each value.
    s.x.push_back(0);
    s.y.push_back(0);
    for (std::size_t i = 0; i < sorted.size(); ++i) {
      s.x.push_back(sorted[i] * 100);
      s.y.push_back(100.0 * double(i) / double(sorted.size()));
      s.x.push_back(sorted[i] * 100);
      s.y.push_back(100.0 * double(i + 1) / double(sorted.size()));
    }
    series.push_back(std::move(s));
  }
  Series threshold{fmt::format("lost > {:.0f} cm", lost_threshold_m * 100),
                   {lost_threshold_m * 100, lost_threshold_m * 100},
                   {0, 100},
                   cv::Scalar(40, 39, 214),
                   1,
                   true};
  // The curves run on at 100 % to a tenth past the largest value or the threshold, so
  // that the threshold line stands inside the plot.
  for (Series& s : series) {
    s.x.push_back(1.1 * largest * 100);
    s.y.push_back(100);
  }
  series.push_back(threshold);
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  save(linePlot(series, title, "mean joint error (cm)", "share at or below (%)", true), file);
}

}  // namespace hulltrack
