#pragma once
// Synthetic calibration boards for the calibration tests: random hand-held placements and
// images of a checkerboard rendered through a camera's full model (distortion included).
#include <Eigen/Geometry>
#include <map>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hulltrack/calibration.hpp"

namespace hulltrack::test {

// Board pose in a camera's frame: x_cam = R x_board + t.
struct BoardPlacement {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// A hand-held board facing the camera: centre 0.7-1.6 m away and up to 0.25 of the depth
// off the axis, tilted up to 55 degrees, any in-plane rotation.
inline BoardPlacement randomPlacement(const BoardSpec& board, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  const double depth = 1.15 + 0.45 * u(rng);
  const Eigen::Vector3d centre(0.25 * depth * u(rng), 0.2 * depth * u(rng), depth);
  const Eigen::Vector3d tilt_axis(u(rng), u(rng), 0);
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(55.0 * M_PI / 180 * std::abs(u(rng)), tilt_axis.normalized()).matrix();
  const Eigen::Matrix3d spin = Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d::UnitZ()).matrix();
  BoardPlacement p;
  p.R = tilt * spin;
  const cv::Point3d far = board.corner(board.cornerCount() - 1);
  p.t = centre - p.R * Eigen::Vector3d(far.x / 2, far.y / 2, 0);
  return p;
}

// Renders a checkerboard (one square of white margin around it, on a grey background)
// through `camera` (its pose ignored: the placement is in the camera frame), 2x2
// supersampled, slightly blurred, with 2 grey levels of noise. The outer square diagonal
// to corner 0 is dark, as BoardSpec's labelling convention expects.
inline cv::Mat renderBoard(const BoardSpec& board, const Camera& camera,
                           const BoardPlacement& placement, std::mt19937& rng) {
  constexpr int kSuper = 2;
  const int w = camera.width * kSuper, h = camera.height * kSuper;
  // Normalised undistorted coordinates of every supersampled pixel, cached per camera.
  static std::map<std::tuple<double, double, double, double, int, int>, cv::Mat> cache;
  cv::Mat& normalised = cache[{camera.fx, camera.fy, camera.cx, camera.distortion[0], w, h}];
  if (normalised.empty()) {
    normalised.create(h, w, CV_64FC2);
    for (int b = 0; b < h; ++b)
      for (int a = 0; a < w; ++a) {
        const double u = (a + 0.5) / kSuper - 0.5, v = (b + 0.5) / kSuper - 0.5;
        const Eigen::Vector2d n =
            camera.undistort({(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy});
        normalised.at<cv::Vec2d>(b, a) = {n.x(), n.y()};
      }
  }
  // Ray through each pixel meets the board plane: board point = H^-1 (x, y, 1) with
  // H = [r1 r2 t] (board plane -> normalised image).
  Eigen::Matrix3d H;
  H << placement.R.col(0), placement.R.col(1), placement.t;
  const Eigen::Matrix3d Hinv = H.inverse();
  const double s = board.square_m;
  cv::Mat out(h, w, CV_32F);
  for (int b = 0; b < h; ++b)
    for (int a = 0; a < w; ++a) {
      const cv::Vec2d n = normalised.at<cv::Vec2d>(b, a);
      const Eigen::Vector3d q = Hinv * Eigen::Vector3d(n[0], n[1], 1);
      float value = 100;  // background
      if (q.z() > 0) {
        const double gx = q.x() / q.z() / s, gy = q.y() / q.z() / s;  // corner-grid units
        if (gx > -2 && gy > -2 && gx < board.cols + 1 && gy < board.rows + 1) {
          value = 235;  // white margin
          if (gx > -1 && gy > -1 && gx < board.cols && gy < board.rows) {
            const int i = int(std::floor(gx)), j = int(std::floor(gy));
            value = ((i + j) % 2 == 0) ? 25 : 235;
          }
        }
      }
      out.at<float>(b, a) = value;
    }
  cv::Mat small;
  cv::resize(out, small, {camera.width, camera.height}, 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, {0, 0}, 0.6);
  cv::Mat noise(small.size(), CV_32F);
  cv::RNG noise_rng(rng());
  noise_rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0);
  small += noise;
  cv::Mat gray8, bgr;
  small.convertTo(gray8, CV_8U);
  cv::cvtColor(gray8, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

}  // namespace hulltrack::test
