#include "hulltrack/camera.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "hulltrack/error.hpp"

namespace hulltrack {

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
}

}  // namespace hulltrack
