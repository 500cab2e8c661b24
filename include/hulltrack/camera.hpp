#pragma once
// Pinhole camera with OpenCV's 5-coefficient distortion model.
//
// Conventions (see README "Coordinates and units"):
//   x_cam = R * x_world + t            (world -> camera, metres)
//   pixel (0,0) is the centre of the top-left pixel, u to the right, v down.
//   distortion = {k1, k2, p1, p2, k3}  (OpenCV order), applied to normalised coordinates.
// project() agrees with cv::projectPoints to 1e-6 px (tests/test_camera.cpp).
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

namespace hulltrack {

struct Camera {
  std::string name;
  int width = 0;  // image size in pixels
  int height = 0;
  double fx = 1, fy = 1, cx = 0, cy = 0;            // intrinsics in pixels
  std::array<double, 5> distortion{};               // k1 k2 p1 p2 k3
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world -> camera rotation
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // world -> camera translation (m)

  // Camera centre in world coordinates: C = -R^T t.
  Eigen::Vector3d centre() const;
  // Camera-frame point of a world point.
  Eigen::Vector3d toCamera(const Eigen::Vector3d& world) const { return R * world + t; }
  // Pixel of a world point, through the distortion. Empty when the point is not in
  // front of the camera (z <= 1e-9 m).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world) const;
  // Distortion applied to a normalised image point (x/z, y/z).
  Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
  // Inverse of distort() by fixed-point iteration (as cv::undistortPoints does).
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted_normalised) const;
  // Unit world-space direction of the ray through a pixel, distortion included.
  Eigen::Vector3d rayDirection(const Eigen::Vector2d& pixel) const;
  // True when the pixel (rounded to nearest) lies inside the image.
  bool inImage(const Eigen::Vector2d& pixel) const;
  // Throws hulltrack::Error naming the camera and the field when a value is
  // non-finite, the image size is not positive, R is not a rotation, or a value no real
  // camera has: a focal length outside 0.05 to 100 times the image's larger side, fx and
  // fy more than a factor 5 apart, the principal point more than half the image outside
  // it, |p1| or |p2| above 0.1, or radial distortion that changes the frame's corner
  // radius more than a factor 4.
  void validate() const;
};

}  // namespace hulltrack
