#include "hulltrack/camera.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "hulltrack/error.hpp"

namespace hulltrack {

namespace {

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// Bounds no real camera leaves (Camera::validate): a field of view between about 0.6 and
// 170 degrees, square-ish pixels, the principal point near the image, and a radial
// distortion that changes the frame's corner radius by at most a factor 4.
void checkPlausible(const Camera& c) {
  auto fail = [&](const std::string& field, const std::string& why) {
    throw Error("camera '" + c.name + "': field '" + field + "' " + why);
  };
  const double size = std::max(c.width, c.height);
  for (const double f : {c.fx, c.fy})
    if (f < 0.05 * size || f > 100 * size)
      fail("camera_matrix", "has a focal length of " + number(f) + " px, implausible for a " +
                                std::to_string(c.width) + "x" + std::to_string(c.height) +
                                " image (expected " + number(0.05 * size) + " to " +
                                number(100 * size) + " px)");
  if (c.fx > 5 * c.fy || c.fy > 5 * c.fx)
    fail("camera_matrix", "has focal lengths fx " + number(c.fx) + " and fy " + number(c.fy) +
                              " px, more than a factor 5 apart");
  if (c.cx < -0.5 * c.width || c.cx > 1.5 * c.width || c.cy < -0.5 * c.height ||
      c.cy > 1.5 * c.height)
    fail("camera_matrix", "has its principal point (" + number(c.cx) + ", " + number(c.cy) +
                              ") far outside the " + std::to_string(c.width) + "x" +
                              std::to_string(c.height) + " image");
  const auto [k1, k2, p1, p2, k3] = c.distortion;
  if (std::abs(p1) > 0.1 || std::abs(p2) > 0.1)
    fail("distortion_coefficients", "has tangential coefficients p1 " + number(p1) + ", p2 " +
                                        number(p2) +
                                        " beyond +-0.1 (a lens is off-centre by far less)");
  // The frame's farthest corner, as a distorted normalised radius.
  double corner = 0;
  for (const double u : {-0.5, c.width - 0.5})
    for (const double v : {-0.5, c.height - 0.5})
      corner = std::max(corner, std::hypot((u - c.cx) / c.fx, (v - c.cy) / c.fy));
  // Walk the undistorted radius r out until its distorted radius reaches the corner.
  const double step = corner / 2000;
  double r = 0, distorted = 0;
  while (distorted < corner) {
    r += step;
    const double r2 = r * r;
    const double slope = 1 + r2 * (3 * k1 + r2 * (5 * k2 + r2 * 7 * k3));
    distorted = r * (1 + r2 * (k1 + r2 * (k2 + r2 * k3)));
    // A fit may fold back near the corners, beyond the calibration's points (utrecht4's
    // do): the walk stops there.
    if (!(slope > 0)) break;
    if (r > 4 * corner)
      fail("distortion_coefficients", "(k1 " + number(k1) + ", k2 " + number(k2) + ", k3 " +
                                          number(k3) +
                                          ") would make the frame see more than 4 times its "
                                          "undistorted size");
  }
  if (r < corner / 4)
    fail("distortion_coefficients", "(k1 " + number(k1) + ", k2 " + number(k2) + ", k3 " +
                                        number(k3) +
                                        ") shrinks the frame's field of view more than 4 times");
}

}  // namespace

Eigen::Vector3d Camera::centre() const { return -R.transpose() * t; }

Eigen::Vector2d Camera::distort(const Eigen::Vector2d& p) const {
  // OpenCV's model (cv::projectPoints): radial k1 k2 k3, tangential p1 p2.
  const auto [k1, k2, p1, p2, k3] = distortion;
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d Camera::undistort(const Eigen::Vector2d& d) const {
  // Fixed-point iteration x <- (d - tangential(x)) / radial(x), as cv::undistortPoints,
  // run until the change is below 1e-14 (converges for the distortions real lenses have
  // inside the image).
  const auto [k1, k2, p1, p2, k3] = distortion;
  Eigen::Vector2d p = d;
  for (int i = 0; i < 100; ++i) {
    const double x = p.x(), y = p.y();
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    const Eigen::Vector2d next((d.x() - dx) / radial, (d.y() - dy) / radial);
    const double change = (next - p).squaredNorm();
    p = next;
    if (change < 1e-28) break;
  }
  return p;
}

std::optional<Eigen::Vector2d> Camera::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d c = toCamera(world);
  if (!(c.z() > 1e-9)) return std::nullopt;
  const Eigen::Vector2d d = distort({c.x() / c.z(), c.y() / c.z()});
  return Eigen::Vector2d(fx * d.x() + cx, fy * d.y() + cy);
}

Eigen::Vector3d Camera::rayDirection(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = undistort({(pixel.x() - cx) / fx, (pixel.y() - cy) / fy});
  return (R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
}

bool Camera::inImage(const Eigen::Vector2d& pixel) const {
  const double u = std::round(pixel.x()), v = std::round(pixel.y());
  return u >= 0 && v >= 0 && u < width && v < height;
}

void Camera::validate() const {
  auto fail = [&](const std::string& field, const std::string& why) {
    throw Error("camera '" + name + "': field '" + field + "' " + why);
  };
  if (width <= 0 || height <= 0) fail("image_width/image_height", "must be positive");
  for (double v : {fx, fy, cx, cy})
    if (!std::isfinite(v)) fail("camera_matrix", "has a non-finite entry");
  if (fx <= 0 || fy <= 0) fail("camera_matrix", "has a non-positive focal length");
  for (double v : distortion)
    if (!std::isfinite(v)) fail("distortion_coefficients", "has a non-finite entry");
  if (!R.allFinite()) fail("rotation", "has a non-finite entry");
  if (!t.allFinite()) fail("translation", "has a non-finite entry");
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    fail("rotation", "is not a rotation matrix (R R^T != I or det R < 0)");
  checkPlausible(*this);
}

}  // namespace hulltrack
