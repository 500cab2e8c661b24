// Intrinsic calibration from board views: view selection for spread, cv::calibrateCamera
// with the 5-coefficient distortion model, outlier views dropped once.
#include <fmt/core.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>

#include "calib/internal.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

// Where and how a view shows the board, as a point in a feature space in which distance
// means "teaches the calibration something different": image position of the board's
// centre, its apparent size and its tilt (the projected outline's edge-length ratios).
std::vector<double> viewFeature(const BoardSpec& board, cv::Size size, const BoardDetection& v) {
  std::vector<cv::Point2f> plane;
  for (int id : v.ids) {
    const cv::Point3d c = board.corner(id);
    plane.emplace_back(float(c.x), float(c.y));
  }
  const cv::Mat H = cv::findHomography(plane, v.pixels, 0);
  const double w = (board.innerCornersX() - 1) * board.square_m;
  const double h = (board.innerCornersY() - 1) * board.square_m;
  std::vector<cv::Point2d> outline{{0, 0}, {w, 0}, {w, h}, {0, h}, {w / 2, h / 2}}, image;
  if (H.empty()) return {0, 0, 0, 0, 0};
  cv::perspectiveTransform(outline, image, H);
  const double diagonal = std::hypot(size.width, size.height);
  auto len = [&](int a, int b) { return cv::norm(image[a] - image[b]); };
  const double top = len(0, 1), right = len(1, 2), bottom = len(2, 3), left = len(3, 0);
  double twice_area = 0;  // shoelace formula over the outline
  for (int k = 0; k < 4; ++k) twice_area += image[k].cross(image[(k + 1) % 4]);
  const double scale = std::sqrt(std::abs(twice_area) / 2) / diagonal;
  return {image[4].x / size.width, image[4].y / size.height, 2 * scale,
          (top - bottom) / (top + bottom), (left - right) / (left + right)};
}

// Greedy farthest-point selection: the view with the largest board first, then always the
// view farthest from everything chosen so far.
std::vector<std::size_t> pickSpreadViews(const std::vector<std::vector<double>>& features,
                                         std::size_t count) {
  const std::size_t n = features.size();
  if (n <= count) {
    std::vector<std::size_t> all(n);
    std::iota(all.begin(), all.end(), 0);
    return all;
  }
  auto dist2 = [&](std::size_t a, std::size_t b) {
    double s = 0;
    for (std::size_t k = 0; k < features[a].size(); ++k)
      s += (features[a][k] - features[b][k]) * (features[a][k] - features[b][k]);
    return s;
  };
  std::size_t first = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (features[i][2] > features[first][2]) first = i;
  std::vector<std::size_t> chosen{first};
  std::vector<double> nearest(n, 1e30);
  while (chosen.size() < count) {
    std::size_t best = 0;
    double best_d = -1;
    for (std::size_t i = 0; i < n; ++i) {
      nearest[i] = std::min(nearest[i], dist2(i, chosen.back()));
      if (nearest[i] > best_d) {
        best_d = nearest[i];
        best = i;
      }
    }
    chosen.push_back(best);
  }
  return chosen;
}

struct CalibrationRun {
  double rms = 0;
  cv::Mat K, dist;
  std::vector<double> per_view_rms;
};

CalibrationRun runCalibration(const BoardSpec& board, cv::Size size,
                              const std::vector<const BoardDetection*>& views) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const BoardDetection* v : views) {
    object.emplace_back();
    for (int id : v->ids) {
      const cv::Point3d c = board.corner(id);
      object.back().emplace_back(float(c.x), float(c.y), 0.f);
    }
    image.push_back(v->pixels);
  }
  CalibrationRun run;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intrinsics, std_extrinsics, per_view;
  run.K = cv::Mat::eye(3, 3, CV_64F);
  run.dist = cv::Mat::zeros(1, 5, CV_64F);
  // flags = 0: fx, fy, cx, cy free; k1 k2 p1 p2 k3 (OpenCV's 5-coefficient model).
  run.rms = cv::calibrateCamera(object, image, size, run.K, run.dist, rvecs, tvecs, std_intrinsics,
                                std_extrinsics, per_view, 0,
                                {cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 1e-10});
  run.per_view_rms.assign(per_view.begin<double>(), per_view.end<double>());
  return run;
}

}  // namespace

IntrinsicsResult calibrateIntrinsics(const BoardSpec& board, cv::Size image_size,
                                     const std::vector<BoardDetection>& views,
                                     const IntrinsicsOptions& options) {
  std::vector<const BoardDetection*> usable;
  for (const BoardDetection& v : views)
    if (v.pixels.size() >= 6 && v.pixels.size() == v.ids.size()) usable.push_back(&v);
  if (int(usable.size()) < options.min_views)
    throw Error(
        fmt::format("the board ({}) was found in {} usable views; intrinsics need at "
                    "least {}",
                    board.describe(), usable.size(), options.min_views));
  std::vector<std::vector<double>> features;
  for (const BoardDetection* v : usable) features.push_back(viewFeature(board, image_size, *v));
  std::vector<const BoardDetection*> chosen;
  for (std::size_t i : pickSpreadViews(features, std::size_t(std::max(options.max_views, 1))))
    chosen.push_back(usable[i]);

  CalibrationRun run = runCalibration(board, image_size, chosen);
  // One outlier pass: a view far worse than the others (a mislabelled or motion-blurred
  // detection) pulls the whole solution, so it is dropped and the calibration redone.
  std::vector<double> sorted = run.per_view_rms;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::vector<const BoardDetection*> kept;
  for (std::size_t i = 0; i < chosen.size(); ++i)
    if (run.per_view_rms[i] <= std::max(3 * median, 0.5)) kept.push_back(chosen[i]);
  if (kept.size() < chosen.size() && int(kept.size()) >= options.min_views) {
    chosen = kept;
    run = runCalibration(board, image_size, chosen);
  }

  IntrinsicsResult result;
  result.camera.width = image_size.width;
  result.camera.height = image_size.height;
  result.camera.fx = run.K.at<double>(0, 0);
  result.camera.fy = run.K.at<double>(1, 1);
  result.camera.cx = run.K.at<double>(0, 2);
  result.camera.cy = run.K.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) result.camera.distortion[i] = run.dist.at<double>(i);
  result.rms_px = run.rms;
  result.views_found = int(usable.size());
  result.views_used = int(chosen.size());
  if (board.orientationAmbiguous())
    result.warnings.push_back(fmt::format(
        "the {} looks the same after a half turn (inner-corner counts of equal parity): "
        "harmless for intrinsics, but extrinsics from it need a prior rig or given corners to "
        "fix its orientation; a board with one odd and one even count avoids this",
        board.describe()));
  if (run.rms > options.max_rms_px)
    result.warnings.push_back(fmt::format(
        "RMS reprojection error {:.3f} px is above {:.3f} px: check the board size, focus and "
        "motion blur",
        run.rms, options.max_rms_px));
  return result;
}

IntrinsicsResult calibrateIntrinsics(const BoardSpec& board, FrameSource& source,
                                     const std::string& camera_name,
                                     const IntrinsicsOptions& options) {
  const int count = source.count();
  const int step =
      options.frame_step > 0 ? options.frame_step : (count > 0 ? std::max(1, count / 150) : 1);
  const int to_examine = count > 0 ? (count + step - 1) / step : -1;
  std::vector<BoardDetection> views;
  cv::Mat frame;
  int examined = 0;
  for (int index = 0; source.read(index, frame); index += step) {
    BoardDetection d = detectBoard(board, frame, options.detect);
    if (d.found()) views.push_back(std::move(d));
    ++examined;
    if (options.progress) options.progress(examined, to_examine, int(views.size()));
  }
  if (views.empty())
    throw Error(
        fmt::format("camera '{}': the board was never found in {} frames of {}: looked for a {} "
                    "(COLSxROWS counts INNER corners: a board of 9x7 squares has 8x6)",
                    camera_name, examined, source.path(), board.describe()));
  if (int(views.size()) < options.min_views)
    throw Error(fmt::format(
        "camera '{}': the board ({}) was found in only {} of {} frames examined of {}; "
        "intrinsics need at least {} views (examine more frames with a smaller step, or "
        "record more views)",
        camera_name, board.describe(), views.size(), examined, source.path(), options.min_views));
  IntrinsicsResult result = calibrateIntrinsics(board, source.size(), views, options);
  result.camera.name = camera_name;
  result.frames_examined = examined;
  for (std::string& w : result.warnings) w = "camera '" + camera_name + "': " + w;
  return result;
}

}  // namespace hulltrack
